"""The Examples in the docstrings run and print what they say."""

import doctest
import importlib

import pytest

MODULES = [
    "workbench.plant.gyroscopic",
    "workbench.plant.modal",
    "workbench.plant.spacecraft",
    "workbench.plant.calibration",
    "workbench.plant.structures",
    "workbench.plant.actuators",
    "workbench.plant.panel",
    "workbench.laws.coupled",
    "workbench.designs",
    "workbench.laws.modal",
    "workbench.laws.observer",
    "workbench.loops",
    "workbench.simulation.simulator",
    "workbench.studies.store",
    "workbench.plant.synthetic",
    "workbench.analysis.campbell",
    "workbench.plant.bearings",
    "workbench.plant.spinning",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
