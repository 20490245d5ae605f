"""The paper's printed data (Sec. VII, Table 1) and what they imply.

The paper prints the inputs of Eqs. (62)-(67) only in part and rounded:
the panel frequencies ``Lambda_i`` to five decimals, the mass matrix of
Table 1 to six, and not the spin rate at all. This module keeps the
printed numbers as printed and derives the model's parameters from them
(docs/theory.md, "The paper's spacecraft"):

1. Stiffness normalization. "The appendage eigenvalue problem was
   normalized with respect to the stiffness matrix" (each panel's modes
   ``phi^T K phi = 1``) and "the appendage motion was assumed to be
   antisymmetric" (two panels move alike, so every integral over
   ``m_E`` in Eq. 62 is twice a panel's). Hence
   ``m_i Lambda_i^2 = 2`` and ``k_zeta_zeta = 2 I`` (Eq. 67c).
2. ``a2`` and ``a5``. Table 1 prints only the combinations
   ``m2 - a2^2 / C``, ``m5 - a5^2 / C`` and ``-a2 a5 / C``; with
   ``m2 = 2 / Lambda_2^2`` they give ``a2`` and ``a5``. The sign of the
   (2, 5) entry is not legible; it is taken negative (``a2, a5 > 0``),
   which changes no frequency (it is the sign of ``zeta5``).
3. Rounding. ``m_i = 2 / Lambda_i^2`` from the printed ``Lambda_1`` and
   ``Lambda_3`` does not round to Table 1 (0.497917 against 0.497918,
   0.064994 against 0.064995): the printed frequencies are themselves
   rounded. Each ``Lambda_i`` is taken as the midpoint of the values that
   round both to the printed ``Lambda_i`` and, through
   ``2 / Lambda_i^2``, to the printed ``m_i``.
4. Spin rate. Fitted to the eight printed spacecraft frequencies by
   `workbench.calibrate` (the target is in designs/dual_spin_1979.toml);
   the fitted value is recorded here as `SPIN_RATE`, and a test refits it.
"""

import math
from typing import Any

import numpy as np

from ..errors import CalibrationError
from ..types import FloatArray

__all__ = [
    "ROTOR_TRANSVERSE_INERTIA",
    "ROTOR_AXIAL_INERTIA",
    "INERTIA",
    "PRINTED_APPENDAGE_FREQUENCIES",
    "TABLE_1",
    "STIFFNESS_NORMALIZATION",
    "SPIN_RATE",
    "MISPRINTS",
    "applies_to",
    "parameters",
    "reconciled_frequencies",
]

#: Sec. VII: A_R, C_R [kg cm^2].
ROTOR_TRANSVERSE_INERTIA = 400.0
ROTOR_AXIAL_INERTIA = 2000.0
#: Sec. VII: A, B, C [kg cm^2].
INERTIA = (2500.0, 8000.0, 12000.0)

#: Sec. VII: Lambda_1..Lambda_6 [rad/s], printed to five decimals.
PRINTED_APPENDAGE_FREQUENCIES = (2.00418, 3.28803, 5.54724, 14.27581, 14.38874, 19.16829)
APPENDAGE_DECIMALS = 5

#: Table 1, the nonzero upper-triangle entries of m, (row, column) 1-based
#: over q = [theta1, theta2, zeta1..zeta6]. Printed to six decimals except
#: (4, 7), printed to twelve with an illegible sign.
TABLE_1 = {
    (1, 1): 2500.0,
    (1, 5): 5.290291,
    (1, 8): -0.634023,
    (2, 2): 8000.0,
    (2, 3): -54.714107,
    (2, 6): 1.313164,
    (3, 3): 0.497918,
    (4, 4): 0.182460,
    (4, 7): -0.000000000088,
    (5, 5): 0.064995,
    (6, 6): 0.009814,
    (7, 7): 0.009660,
    (8, 8): 0.005443,
}
TABLE_1_DECIMALS = {(4, 7): 12}
TABLE_1_DEFAULT_DECIMALS = 6

#: m_i Lambda_i^2: each panel's modes normalized to unit modal stiffness,
#: two panels in antisymmetric motion.
STIFFNESS_NORMALIZATION = 2.0

#: Rotor spin rate [rad/s] fitted to the paper's eight frequencies by
#: ``workbench calibrate designs/dual_spin_1979.toml`` (not printed in the
#: paper; 6.28 = 2 pi to three figures fits as well).
SPIN_RATE = 6.279995832


def table_1_decimals(entry: tuple[int, int]) -> int:
    """Number of decimals to which Table 1 prints `entry`.

    Parameters
    ----------
    entry : (int, int)
        ``(row, column)``, 1-based.

    Returns
    -------
    int
    """
    return TABLE_1_DECIMALS.get(entry, TABLE_1_DEFAULT_DECIMALS)


def _in_plane_coefficients(lambda_2: float) -> tuple[float, float]:
    """``a2, a5`` from Table 1's (4, 4) and (4, 7) entries."""
    big_c = INERTIA[2]
    m_2 = STIFFNESS_NORMALIZATION / lambda_2**2
    a_2 = math.sqrt(big_c * (m_2 - TABLE_1[(4, 4)]))
    a_5 = -TABLE_1[(4, 7)] * big_c / a_2
    return a_2, a_5


def reconciled_frequencies() -> FloatArray:
    """Panel frequencies consistent with both the print and Table 1.

    For each ``Lambda_i`` whose modal mass Table 1 prints (diagonal
    entries (3, 3), (5, 5)-(8, 8); the (7, 7) entry is ``m5 - a5^2 / C``),
    the interval of values that round to the printed ``Lambda_i`` is
    intersected with the interval whose ``2 / Lambda_i^2`` rounds to the
    printed entry; the midpoint is returned. ``Lambda_2`` (Table 1 prints
    only ``m2 - a2^2 / C``) stays as printed.

    Returns
    -------
    ndarray, shape (6,)
        ``Lambda_1..6`` [rad/s].

    Raises
    ------
    CalibrationError
        If an intersection is empty (the prints would contradict the
        stiffness normalization).
    """
    printed = np.array(PRINTED_APPENDAGE_FREQUENCIES)
    half_print = 0.5 * 10.0**-APPENDAGE_DECIMALS
    _, a_5 = _in_plane_coefficients(printed[1])
    diagonal = {0: (3, 3), 2: (5, 5), 3: (6, 6), 4: (7, 7), 5: (8, 8)}
    result = printed.copy()
    for index, entry in diagonal.items():
        correction = a_5**2 / INERTIA[2] if index == 4 else 0.0
        half_table = 0.5 * 10.0 ** -table_1_decimals(entry)
        mass = TABLE_1[entry] + correction
        low = max(
            printed[index] - half_print, math.sqrt(STIFFNESS_NORMALIZATION / (mass + half_table))
        )
        high = min(
            printed[index] + half_print, math.sqrt(STIFFNESS_NORMALIZATION / (mass - half_table))
        )
        if low > high:
            raise CalibrationError(
                f"Lambda_{index + 1} = {printed[index]} and Table 1 entry {entry} = "
                f"{TABLE_1[entry]} contradict m_i Lambda_i^2 = {STIFFNESS_NORMALIZATION}"
            )
        result[index] = 0.5 * (low + high)
    return result


def parameters(spin_rate: float = SPIN_RATE) -> dict[str, Any]:
    """Keyword arguments of `DualSpinSpacecraft` for the paper's case.

    Parameters
    ----------
    spin_rate : float
        ``Omega`` [rad/s] (default the fitted `SPIN_RATE`).

    Returns
    -------
    dict
        By parameter name.
    """
    frequencies = reconciled_frequencies()
    a_2, a_5 = _in_plane_coefficients(frequencies[1])
    a = np.array([-TABLE_1[(2, 3)], a_2, 0.0, -TABLE_1[(2, 6)], a_5, 0.0])
    b = np.array([0.0, 0.0, TABLE_1[(1, 5)], 0.0, 0.0, TABLE_1[(1, 8)]])
    return {
        "rotor_transverse_inertia": ROTOR_TRANSVERSE_INERTIA,
        "rotor_axial_inertia": ROTOR_AXIAL_INERTIA,
        "inertia": INERTIA,
        "spin_rate": spin_rate,
        "appendage_frequencies": frequencies,
        "modal_masses": STIFFNESS_NORMALIZATION / frequencies**2,
        "a": a,
        "b": b,
    }


#: Misprints and garbled equations of the print, found while reproducing it:
#: (where, as printed, as implemented, how it was checked). docs/theory.md shows
#: the same table (a test keeps the two equal).
MISPRINTS = (
    (
        "Eq. (3)",
        "garbled",
        "`M = [[m, 0], [0, k]]`, `G = [[g, k], [-k, 0]]`",
        "`M ẋ + G x = [Q; 0]` reproduces Eq. (1) (`test_statespace_reproduces_eq1`)",
    ),
    (
        "Eq. (17)",
        "`ω_dr = (1 − ζ_r²)^½ ω_r²`",
        "`ω_dr = (1 − ζ_r²)^½ ω_r` (dimensionally; the poles of `[[0, ω], [−ω, −2ζω]]`)",
        "poles of the interconnected loop "
        "(`test_proportional_loop_poles_and_the_damped_frequency`); the exact route against `expm`",
    ),
    (
        "Eq. (63), last term",
        "`+½ Ω² (C_R − A_R)(θ1² + θ2²)`",
        "the kinetic energy carries `−½ Ω² (C_R − A_R)(θ1² + θ2²)`, as in Eqs. (57) and (60); "
        "only this sign gives the positive `k_θθ = Ω² (C_R − A_R)` of Eq. (67c)",
        "Lagrange's equations of Eq. (60)",
    ),
    (
        "Eq. (63)",
        "`½ (m5 − a5²/C) ζ̇3²`",
        "`ζ̇5²`",
        "Eq. (67a)",
    ),
    (
        "Eq. (67a)",
        "`−a2 a3 / C` and `m5 − a3²/C`",
        "`−a2 a5 / C` and `m5 − a5²/C` (with `a3 = 0` the printed entries would be trivial)",
        "Table 1's nonzero (4, 7) entry",
    ),
    (
        "Eq. (66)",
        "`−m_ηζ`, `−g_ζθ`, `−k_θζ` in the lower blocks",
        "the transposes `m_θζᵀ`, `g_θζᵀ = 0`, `k_θζᵀ = 0`",
        "symmetry of m and k",
    ),
    (
        "Table 1, (4, 7)",
        "`0.000000000088`, sign illegible",
        "`−8.8e-11` (`a2, a5 > 0`)",
        "no frequency depends on the sign",
    ),
    (
        "Sec. VII",
        "`Λ1 = 2.00418`, `Λ3 = 5.54724` vs Table 1",
        "refined within their rounding (above)",
        "`test_refined_panel_frequencies_round_to_both_prints`",
    ),
    (
        "Sec. VII",
        "spin rate not printed",
        "fitted: 6.279996 rad/s (≈ 6.28)",
        "`test_paper_spin_rate_is_the_recorded_fit`",
    ),
)


def applies_to(plant: object, rtol: float = 1e-6) -> bool:
    """Whether `plant` is the paper's spacecraft: a dual-spin plant whose
    every parameter equals the paper's (`parameters`) to `rtol`. The report
    shows the paper's own sections (its misprints) for it alone.

    Parameters
    ----------
    plant : object
        A design's plant (any model).
    rtol : float
        Relative tolerance of the comparison.

    Returns
    -------
    bool
    """
    expected = parameters()
    try:
        values = {name: np.asarray(getattr(plant, name), dtype=float) for name in expected}
    except (AttributeError, TypeError, ValueError):
        return False
    return all(
        values[name].shape == np.shape(value)
        and np.allclose(values[name], value, rtol=rtol, atol=0.0)
        for name, value in expected.items()
    )
