"""Damped Campbell diagram cost: the batched route against eigenvalue loops.

For damped rotors ``m q'' + (c + Omega g_1) q' + (k + h + Omega h_1) q = Q``
(`fe_rotor`'s Timoshenko shaft, disks and anisotropic bearings, with
bearing damping, a cross-coupled bearing stiffness growing with the spin
rate and internal (Kelvin-Voigt) shaft damping: ``beta k_shaft`` in ``c``
and its circulatory part in ``Omega h_1``; n = 4 (elements + 1), unstable
above an onset within the range) and a Jeffcott rotor
(n = 2), at N spin rates, times in interleaved rounds (best of the rounds
for each column, so that a slow spell of the shared machine touches all
columns alike):

- ``batched``: `damped_campbell_problem(...).eigenvalues(rates)`, the
  eigenvalues at every speed, the solve with ``m`` included;
- ``locus``: `damped_campbell_locus`, the Campbell diagram: those
  eigenvalues followed as branches and the onset of instability
  root-found;
- ``map``: `stability_map(plant.system, rates)` end to end (a
  `GyroscopicSystem` per speed, the affinity check, the eigenvalues,
  tracking and onset);
- ``eigvals loop``: ``scipy.linalg.eigvals`` of the state matrix
  ``A_0 + Omega A_1`` at each speed (eigenvalues only): the baseline of
  the target;
- ``eig loop``: ``scipy.linalg.eig`` (values and vectors), for information;
- ``old map``, ``old locus``: the routes `stability_map` and
  `spin_rate_locus` took for these plants before (a general modal
  analysis per speed; `parameter_locus` of the state matrices with the
  onset from modal analyses), one round when slow.

The table prints each time and, under it, the ratio of the ``eigvals
loop`` to each column (above 1: faster than the loop); then the accuracy:
the largest difference of ``batched``'s eigenvalues from the loop's
(matched by least distance), relative to each eigenvalue and to the
spectral radius, and the onset.

Run:  python benchmarks/campbell_damped.py [--speeds 50] [--rounds 3]
          [--elements 1 9 49] [--no-old]
"""

import argparse
import os
import time

import numpy as np
import scipy.linalg
import scipy.optimize

from workbench import modal_analysis
from workbench.analysis.campbell import damped_campbell_problem
from workbench.analysis.locus import damped_campbell_locus, parameter_locus, stability_onset
from workbench.analysis.stability_map import stability_map
from workbench.plant.fe_rotor import fe_rotor
from workbench.plant.spinning import SpinningMatrices

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def jeffcott():
    """n = 2: the Jeffcott rotor of the tests, unstable above 52 rad/s."""
    plant = SpinningMatrices(
        2.0 * np.eye(2),
        np.zeros((2, 2)),
        800.0 * np.eye(2),
        spin_rate=0.0,
        c=1.3 * np.eye(2),
        h_per_rate=0.5 * J,
    )
    return "Jeffcott", plant, np.linspace(0.0, 100.0, 50)


def damped_fe_rotor(elements, speeds, loss=0.02, bearing_damping=2e3, cross_per_rate=1e3):
    """`fe_rotor(elements)` with damped, cross-coupled bearings and internal damping.

    The bearings: damping `bearing_damping` [N s/m] on x and y, and a
    cross-coupled stiffness growing with the spin rate (a fluid film's,
    ``F_x = -q y``, ``F_y = q x``, ``q = cross_per_rate Omega``) in ``h_1``.

    Internal damping ``C_i = beta k_shaft`` (the shaft's stiffness without
    the bearings; ``beta = loss / w_max``, so that no mode is overdamped
    over the range) rotates with the shaft: in the stationary frame it adds
    ``C_i`` to the damping and ``Omega C_i J_n`` to the circulatory matrix,
    ``J_n`` turning each node's ``(x, y, rx, ry)`` by -90 degrees about the
    spin axis (``J`` on ``x, y`` and on ``rx, ry``), which commutes with the
    isotropic shaft's stiffness.
    """
    rotor = fe_rotor(elements)
    shaft = fe_rotor(elements, bearings=None)
    m, g1, k = (np.asarray(a.toarray()) for a in (rotor.m, rotor.G, rotor.k))
    k_shaft = shaft.k.toarray()
    n = m.shape[0]
    turn = np.kron(np.eye(2 * (n // 4)), J)  # (x, y) -> (y, -x), (rx, ry) -> (ry, -rx)
    top = float(np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)[-1]))
    internal = (loss / top) * k_shaft
    h1 = internal @ turn
    h1 = 0.5 * (h1 - h1.T)
    c = internal.copy()
    bearings = [0, 4 * (n // 4 - 1)]  # x of the first and last node
    for x in bearings:
        c[x, x] += bearing_damping
        c[x + 1, x + 1] += bearing_damping
        h1[x, x + 1] += cross_per_rate
        h1[x + 1, x] -= cross_per_rate
    plant = SpinningMatrices(
        m, np.zeros((n, n)), k, spin_rate=0.0, g_per_rate=g1, h_per_rate=h1, c=c
    )
    frequencies = modal_analysis(plant.system(0.0)).damped_frequencies
    lowest = float(frequencies[frequencies > 0].min())
    return f"FE rotor, {elements} el.", plant, np.linspace(0.0, 3.0 * lowest, speeds)


def affine_parts(plant):
    """``(m, d_0, d_1, s_0, s_1)`` of a `SpinningMatrices` plant."""
    n = plant.m.shape[0]
    zero = np.zeros((n, n))

    def given(value):
        return zero if value is None else np.asarray(value)

    return (
        np.asarray(plant.m),
        np.asarray(plant.g) + given(plant.c),
        given(plant.g_per_rate),
        np.asarray(plant.k) + given(plant.h),
        given(plant.h_per_rate),
    )


def _poles(system):
    poles = modal_analysis(system).eigenvalues
    return poles[poles != 0]


def old_map(system_at, rates):
    """The route `stability_map` took before: a general modal analysis per speed."""
    bases = [modal_analysis(system_at(rate)) for rate in rates]
    rows = []
    for basis in bases:
        keep = basis.damped_frequencies > 0
        upper = basis.block_eigenvalues[keep, 0]
        rows.append(upper[np.argsort(upper.imag, kind="stable")])
    known = dict(zip(rates.tolist(), bases, strict=True))

    def poles_at(rate):
        basis = known.get(float(rate))
        poles = (modal_analysis(system_at(rate)) if basis is None else basis).eigenvalues
        return poles[poles != 0]

    onset = stability_onset(poles_at, rates)
    tracked = [rows[0]]
    for index in range(1, len(rows)):
        predicted = tracked[-1]
        if index > 1:
            step = (rates[index] - rates[index - 1]) / (rates[index - 1] - rates[index - 2])
            predicted = tracked[-1] + (tracked[-1] - tracked[-2]) * step
        distance = np.abs(predicted[:, None] - rows[index][None, :])
        _, order = scipy.optimize.linear_sum_assignment(distance)
        tracked.append(rows[index][order])
    return np.array(tracked), onset


def old_locus(system_at, rates):
    """The route `spin_rate_locus` took before: `parameter_locus`, onset by modal analysis."""
    locus = parameter_locus(lambda rate: system_at(rate).state_matrices("Q")[0], rates)
    return locus, stability_onset(lambda rate: _poles(system_at(rate)), rates)


def _timed(function):
    start = time.perf_counter()
    result = function()
    return time.perf_counter() - start, result


def largest_differences(ours, theirs):
    """Largest ``|a - b| / |b|`` and ``|a - b| / rho`` over speeds, matched by least distance."""
    relative, scaled = 0.0, 0.0
    for a, b in zip(ours, theirs, strict=True):
        distance = np.abs(a[:, None] - b[None, :])
        rows, cols = scipy.optimize.linear_sum_assignment(distance)
        gap = distance[rows, cols]
        relative = max(relative, float(np.max(gap / np.abs(b[cols]))))
        scaled = max(scaled, float(np.max(gap) / np.abs(b).max()))
    return relative, scaled


def run_case(label, plant, rates, rounds, old):
    m, d0, d1, s0, s1 = affine_parts(plant)
    problem = damped_campbell_problem(m, d0, s0, d_per_rate=d1, s_per_rate=s1)
    a0, a1 = problem.state_matrix(0.0), problem.state_matrix(1.0) - problem.state_matrix(0.0)
    columns = {
        "batched": lambda: damped_campbell_problem(
            m, d0, s0, d_per_rate=d1, s_per_rate=s1
        ).eigenvalues(rates),
        "locus": lambda: damped_campbell_locus(m, d0, s0, rates, d_per_rate=d1, s_per_rate=s1),
        "map": lambda: stability_map(plant.system, rates),
        "eigvals loop": lambda: [scipy.linalg.eigvals(a0 + rate * a1) for rate in rates],
        "eig loop": lambda: [scipy.linalg.eig(a0 + rate * a1) for rate in rates],
    }
    if old:
        columns["old map"] = lambda: old_map(plant.system, rates)
        columns["old locus"] = lambda: old_locus(plant.system, rates)
    problem.eigenvalues(rates[:2])  # warm up (first calls into LAPACK)
    scipy.linalg.eigvals(a0)
    times, results = {}, {}
    for round_ in range(rounds):
        for name, function in columns.items():
            if name.startswith("old") and round_ > 0 and times[name] > 20 * times["eigvals loop"]:
                continue  # slow and not the point: one round is enough
            seconds, results[name] = _timed(function)
            times[name] = min(times.get(name, np.inf), seconds)
    loop = np.array(results["eigvals loop"])
    relative, scaled = largest_differences(results["batched"], loop)
    locus = results["locus"]
    onsets = {"locus": locus.onset, "map": results["map"].onset}
    if old:
        onsets["old map"] = results["old map"][1]
        onsets["old locus"] = results["old locus"][1]
    return {
        "label": label,
        "n": m.shape[0],
        "N": rates.size,
        "times": times,
        "relative": relative,
        "scaled": scaled,
        "onsets": onsets,
        "range": (float(rates[0]), float(rates[-1])),
    }


def print_rows(rows):
    names = ["batched", "locus", "map", "eigvals loop", "eig loop", "old map", "old locus"]
    print("times [s], best of the rounds; ratio = eigvals loop / time (above 1: faster)")
    print(f"{'rotor':<20} {'n':>4} {'N':>4} " + " ".join(f"{name:>12}" for name in names))
    for row in rows:
        cells, ratios = [], []
        base = row["times"]["eigvals loop"]
        for name in names:
            seconds = row["times"].get(name)
            cells.append(f"{'-':>12}" if seconds is None else f"{seconds:>12.4g}")
            ratios.append(f"{'-':>12}" if seconds is None else f"{f'x{base / seconds:.2f}':>12}")
        print(f"{row['label']:<20} {row['n']:>4} {row['N']:>4} " + " ".join(cells))
        print(f"{'  ratio':<20} {'':>4} {'':>4} " + " ".join(ratios))
    print()
    print("accuracy: batched against the eigvals loop (largest over speeds and eigenvalues)")
    for row in rows:
        onsets = ", ".join(
            f"{key} {'none' if value is None else f'{value:.10g}'}"
            for key, value in row["onsets"].items()
        )
        low, high = row["range"]
        print(
            f"{row['label']:<20} |d|/|l| {row['relative']:.1e}, |d|/rho {row['scaled']:.1e}; "
            f"speeds {low:.4g}-{high:.4g} rad/s; onset: {onsets}"
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--speeds", type=int, default=50)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--elements", type=int, nargs="+", default=[1, 9, 49], help="n = 4 (elements + 1)"
    )
    parser.add_argument("--no-jeffcott", action="store_true", help="leave out the n = 2 rotor")
    parser.add_argument("--no-old", action="store_true", help="leave out the old routes")
    arguments = parser.parse_args(argv)
    threads = {key: os.environ.get(key) for key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    print(f"threads: {threads}; load average {os.getloadavg()[0]:.2f}")
    cases = [] if arguments.no_jeffcott else [jeffcott()]
    cases += [damped_fe_rotor(elements, arguments.speeds) for elements in arguments.elements]
    rows = []
    for label, plant, rates in cases:
        if rates.size != arguments.speeds:
            rates = np.linspace(rates[0], rates[-1], arguments.speeds)
        rows.append(run_case(label, plant, rates, arguments.rounds, not arguments.no_old))
    print_rows(rows)


if __name__ == "__main__":
    main()
