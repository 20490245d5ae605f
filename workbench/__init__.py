"""workbench: modal control of gyroscopic flexible structures.

A control-design workbench built on python-control for the modal control
of spinning flexible spacecraft and other gyroscopic structures, after
"Observer Modal Control of Dual-Spin Flexible Spacecraft" (Meirovitch et
al., 1979).

The public names below are imported on first use (PEP 562), so that
``import workbench`` -- and the command line's ``--help`` -- cost nothing
until a name is needed; ``from workbench import compare`` works as usual.
"""

from ._version import __version__
from .lazy import lazy_exports

#: Public name -> the module that defines it.
_EXPORTS = {
    "ActuatedDesign": ".laws",
    "Actuators": ".plant",
    "ArgumentError": ".errors",
    "ArgumentTypeError": ".errors",
    "CalibrationError": ".errors",
    "CalibrationResult": ".plant",
    "CantileverPanel": ".plant.panel",
    "ClosedLoop": ".loops",
    "Comparison": ".analysis.comparison",
    "CoupledObserverDesign": ".laws",
    "Design": ".designs",
    "DesignFileError": ".errors",
    "DimensionError": ".errors",
    "DualSpinSpacecraft": ".plant",
    "ForceAt": ".plant.locations",
    "FrequencyResult": ".analysis.frequency",
    "GyroscopicSystem": ".plant",
    "LocusResult": ".analysis.locus",
    "ModalBasis": ".plant",
    "ModalDamping": ".laws",
    "ModalLaw": ".laws.modal",
    "OptimalModalControl": ".laws.imsc",
    "ModalRealization": ".laws",
    "ModalResiduals": ".plant",
    "NonFiniteError": ".errors",
    "NotPositiveDefiniteError": ".errors",
    "NotSymmetricError": ".errors",
    "NumericalError": ".errors",
    "ObserverBasedDesign": ".laws",
    "ObserverDesign": ".laws",
    "OutputError": ".errors",
    "Placement": ".analysis.placement",
    "PlacementProblem": ".analysis.placement",
    "RelayControl": ".laws",
    "Report": ".report",
    "ResourceLimitError": ".errors",
    "ShapeTable": ".plant.panel",
    "SimulationResult": ".simulation",
    "SingularStiffnessError": ".errors",
    "StateFeedbackDesign": ".laws",
    "Study": ".studies",
    "TorqueOn": ".plant.locations",
    "Trajectory": ".laws",
    "UncontrollableError": ".errors",
    "UnobservableError": ".errors",
    "UnstableDesignError": ".errors",
    "WorkbenchError": ".errors",
    "build_report": ".report",
    "calibrate": ".plant",
    "campbell_frequencies": ".analysis.campbell",
    "campbell_locus": ".analysis.locus",
    "craig_bampton": ".plant.reduction",
    "closed_loop": ".loops",
    "compare": ".analysis.comparison",
    "damping_gain_locus": ".analysis.locus",
    "design_coupled_observer": ".laws",
    "design_lqr": ".laws",
    "design_observer": ".laws",
    "design_pole_placement": ".laws",
    "evaluate_placement": ".analysis.placement",
    "frequency_responses": ".analysis.frequency",
    "load_design": ".designs",
    "read_study": ".studies",
    "modal_analysis": ".plant",
    "observer_gain_locus": ".analysis.locus",
    "parameter_locus": ".analysis.locus",
    "place_actuators": ".analysis.placement",
    "placement_curve": ".analysis.placement",
    "placement_problem": ".analysis.placement",
    "realizability_residual": ".laws.realizability",
    "realization_table": ".laws",
    "realize": ".laws",
    "simulate": ".simulation",
    "spin_rate_locus": ".analysis.locus",
    "unrealizable_share": ".laws.realizability",
    "write_report": ".report",
}

__all__ = ["__version__", *sorted(_EXPORTS)]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
