"""Campbell diagram cost: the batched structured solver against eig loops and ROSS.

For rotor-like lateral models ``m q'' + Omega g_1 q' + k q = 0`` (4 DOF per
node: ``x, y`` and the two slopes; Euler-Bernoulli beam elements with
rotary inertia and gyroscopic terms, rigid disks, anisotropic undamped
bearings), at N spin rates, times in interleaved rounds (best of the
rounds for each column, so that a slow spell of the shared machine
touches all columns alike):

- ``batched``: `workbench.analysis.campbell.campbell_frequencies`, the
  factorization included (``auto``: the plane split, n x n problems);
- ``general``: the same with ``method="general"`` (2n x 2n problems, for
  systems without the plane split), for information;
- ``eig loop``: ``scipy.linalg.eig`` of the 2n state matrix at each speed,
  as a user would call it (eigenvalues and eigenvectors);
- ``eigvals loop``: the same with ``scipy.linalg.eigvals`` (eigenvalues
  only), for information;
- ``locus``: `spin_rate_locus` end to end (one `GyroscopicSystem` per
  speed, the structure check, the solver and the branch tracking), and
  ``old locus``: the route it replaces for these plants (`parameter_locus`
  of the state matrices, ``numpy.linalg.eigvals`` at every speed and
  assignment tracking);
- ``ROSS``: ``Rotor.run_campbell`` (ROSS 2.x) on the same rotor, when a
  file written by the ``ross`` subcommand is given (ROSS computes the
  lowest ``frequencies=6`` modes by ARPACK shift-invert at each speed,
  with eigenvectors and mode tracking; the other columns all n).

The table prints each time, the ratios of the baselines to ``batched``
and the accuracy: the largest relative difference of ``batched`` to the eig
loop over all speeds and frequencies, and the largest relative errors of
both against a reference (the Rayleigh functional of the quadratic
problem, evaluated in long double on eigenvectors refined by one inverse
iteration) at the first, middle and last speed.

Run:  python benchmarks/campbell.py [--speeds 50] [--rounds 3]
          [--ross /work/results/ross_campbell.npz] [--ross-python PYTHON]
With ``--ross-python`` (the python of an environment with ROSS, which needs
neither workbench nor this project's dependencies) the ``ross`` subcommand
is run there: once to export the lateral matrices to the ``--ross`` file,
then once a round per ROSS rotor, so that ROSS's time is interleaved with
the others. Without it, the matrices and ROSS times of an existing
``--ross`` file are used (the times then from another run); without the
file, the generated rotors only. ROSS's environment (ROSS 2.3.0 does not
import with plotly 6):
      python3 -m venv ross-venv
      ross-venv/bin/pip install ross-rotordynamics 'plotly<6'
By hand, in ROSS's environment:
      /path/to/ross-venv/bin/python benchmarks/campbell.py ross
          --out /work/results/ross_campbell.npz
"""

import argparse
import functools
import os
import time

import numpy as np

STEEL = {"density": 7810.0, "young": 211e9}


def _beam_matrices(length, diameter):
    """Translational + rotary mass, stiffness and polar (gyroscopic) element matrices."""
    area, inertia = np.pi * diameter**2 / 4, np.pi * diameter**4 / 64
    rho, young, ell = STEEL["density"], STEEL["young"], length
    translational = (rho * area * ell / 420) * np.array(
        [
            [156, 22 * ell, 54, -13 * ell],
            [22 * ell, 4 * ell**2, 13 * ell, -3 * ell**2],
            [54, 13 * ell, 156, -22 * ell],
            [-13 * ell, -3 * ell**2, -22 * ell, 4 * ell**2],
        ]
    )
    shape = np.array(
        [
            [36, 3 * ell, -36, 3 * ell],
            [3 * ell, 4 * ell**2, -3 * ell, -(ell**2)],
            [-36, -3 * ell, 36, -3 * ell],
            [3 * ell, -(ell**2), -3 * ell, 4 * ell**2],
        ]
    )
    rotary = rho * inertia / (30 * ell) * shape
    stiffness = (young * inertia / ell**3) * np.array(
        [
            [12, 6 * ell, -12, 6 * ell],
            [6 * ell, 4 * ell**2, -6 * ell, 2 * ell**2],
            [-12, -6 * ell, 12, -6 * ell],
            [6 * ell, 2 * ell**2, -6 * ell, 4 * ell**2],
        ]
    )
    return translational + rotary, stiffness, 2.0 * rotary


def rotor_model(lengths, diameters, disks, bearings):
    """Lateral ``m``, ``g_1`` (at unit spin rate), ``k`` of a shaft on bearings.

    Nodes ``0 .. len(lengths)``, 4 DOF each, ordered ``x, y, x', y'``
    (``x'``, ``y'`` the slopes). `disks`: ``(node, mass, diametral, polar)``;
    `bearings`: ``(node, kxx, kyy)``. Plane ``x`` (``x, x'``) and plane ``y``
    are coupled only by the gyroscopic terms.
    """
    nodes = len(lengths) + 1
    n = 4 * nodes
    m, g, k = (np.zeros((n, n)) for _ in range(3))
    for element, (ell, diameter) in enumerate(zip(lengths, diameters, strict=True)):
        mass, stiffness, polar = _beam_matrices(ell, diameter)
        x_dofs = [4 * element, 4 * element + 2, 4 * element + 4, 4 * element + 6]
        y_dofs = [dof + 1 for dof in x_dofs]
        for dofs in (x_dofs, y_dofs):
            m[np.ix_(dofs, dofs)] += mass
            k[np.ix_(dofs, dofs)] += stiffness
        g[np.ix_(x_dofs, y_dofs)] += polar
        g[np.ix_(y_dofs, x_dofs)] -= polar
    for node, mass, diametral, polar in disks:
        x, y, xs, ys = range(4 * node, 4 * node + 4)
        m[x, x] += mass
        m[y, y] += mass
        m[xs, xs] += diametral
        m[ys, ys] += diametral
        g[xs, ys] += polar
        g[ys, xs] -= polar
    for node, kxx, kyy in bearings:
        k[4 * node, 4 * node] += kxx
        k[4 * node + 1, 4 * node + 1] += kyy
    return m, g, k


def _disk(node, outer, inner, width):
    mass = STEEL["density"] * np.pi * (outer**2 - inner**2) / 4 * width
    polar = mass * (outer**2 + inner**2) / 8
    diametral = polar / 2 + mass * width**2 / 12
    return node, mass, diametral, polar


def small_rotor():
    """28 DOF, like ROSS's ``rotor_example``: 6 elements, 2 disks, 2 bearings."""
    return rotor_model(
        [0.25] * 6,
        [0.05] * 6,
        [_disk(2, 0.28, 0.05, 0.07), _disk(4, 0.28, 0.05, 0.07)],
        [(0, 1e6, 0.8e6), (6, 1e6, 0.8e6)],
    )


def compressor_rotor():
    """224 DOF, compressor-like: 55 elements of varying diameter, 7 impellers."""
    rng = np.random.default_rng(7)
    lengths = 0.02 + 0.03 * rng.random(55)
    diameters = 0.09 + 0.05 * np.sin(np.linspace(0, np.pi, 55)) + 0.01 * rng.random(55)
    disks = [_disk(node, 0.32, 0.1, 0.04) for node in (16, 20, 24, 28, 32, 36, 40)]
    return rotor_model(lengths, diameters, disks, [(7, 1.14e8, 1.23e8), (48, 1.14e8, 1.23e8)])


def state_matrix_builder(m, g, k):
    """``Omega -> A(Omega) = [[-m^-1 Omega g, -m^-1 k], [I, 0]]`` (state [q'; q])."""
    n = m.shape[0]
    m_inv_g, m_inv_k = np.linalg.solve(m, g), np.linalg.solve(m, k)
    lower = np.hstack([np.eye(n), np.zeros((n, n))])
    return lambda rate: np.vstack([np.hstack([-rate * m_inv_g, -m_inv_k]), lower])


def reference_frequencies(m, g, k, rate):
    """Frequencies at `rate` to about long-double accuracy, with eig's for comparison.

    Eigenvectors of ``scipy.linalg.eig`` of the state matrix, refined by one
    step of inverse iteration on ``k - w^2 m + i w Omega g``; then the
    Rayleigh functional (the positive root of ``x^H (k - w^2 m + i w
    Omega g) x = 0``), stationary at the eigenvectors, in long double.
    """
    import scipy.linalg

    n = m.shape[0]
    values, vectors = scipy.linalg.eig(state_matrix_builder(m, g, k)(rate))
    upper = np.flatnonzero(values.imag > 0)
    upper = upper[np.argsort(values.imag[upper])]
    eig = values.imag[upper]
    x = vectors[n:, upper]

    def functional(x):
        xl = x.astype(np.clongdouble)
        ml, gl, kl = (a.astype(np.longdouble) for a in (m, g, k))
        a = np.einsum("ij,ij->j", xl.conj(), ml @ xl).real
        b = np.einsum("ij,ij->j", xl.conj(), (1j * rate * gl) @ xl).real
        c = np.einsum("ij,ij->j", xl.conj(), kl @ xl).real
        return (b + np.sqrt(b * b + 4 * a * c)) / (2 * a)

    first = functional(x)
    refined = np.empty_like(x)
    for j in range(n):
        shift = float(first[j]) * (1 + 1e-9)  # off the eigenvalue, for a solvable system
        refined[:, j] = np.linalg.solve(k - shift**2 * m + 1j * shift * rate * g, m @ x[:, j])
    return np.sort(functional(refined)), np.sort(eig)


def _best(times, name, seconds):
    times[name] = min(times.get(name, np.inf), seconds)


def _timed(function):
    start = time.perf_counter()
    result = function()
    return time.perf_counter() - start, result


def run_case(label, m, g, k, rates, rounds, ross=None, locus=True):
    """Time the columns for one rotor; returns a dict of the row's figures.

    `ross`: a float (a ROSS time measured earlier) or a callable returning
    the seconds of one ``run_campbell`` (timed in ROSS's own process, once a
    round, interleaved with the other columns).
    """
    import scipy.linalg

    from workbench import GyroscopicSystem
    from workbench.analysis.campbell import campbell_frequencies
    from workbench.analysis.locus import parameter_locus, spin_rate_locus

    state = state_matrix_builder(m, g, k)

    def system_at(rate):
        return GyroscopicSystem(m, rate * g, k)

    columns = {
        "batched": lambda: campbell_frequencies(m, g, k, rates),
        "general": lambda: campbell_frequencies(m, g, k, rates, method="general"),
        "eig loop": lambda: [scipy.linalg.eig(state(rate)) for rate in rates],
        "eigvals loop": lambda: [scipy.linalg.eigvals(state(rate)) for rate in rates],
    }
    if locus:
        columns["locus"] = lambda: spin_rate_locus(system_at, rates)
        columns["old locus"] = lambda: parameter_locus(
            lambda rate: system_at(rate).state_matrices("Q")[0], rates
        )
    times, results = {}, {}
    campbell_frequencies(m, g, k, rates[:2])  # warm up (first calls into LAPACK)
    scipy.linalg.eig(state(rates[0]))
    for round_ in range(rounds):
        for name, function in columns.items():
            if name == "old locus" and round_ > 0 and times[name] > 20 * times["eig loop"]:
                continue  # slow and not the point: one round is enough
            seconds, results[name] = _timed(function)
            _best(times, name, seconds)
        if callable(ross):
            _best(times, "ROSS", ross())
    batched = results["batched"]
    eig = np.array([np.sort(values.imag[values.imag > 0]) for values, _ in results["eig loop"]])
    errors = {"vs eig": float(np.abs(batched / eig - 1).max())}
    ours, theirs = [], []
    for index in sorted({0, rates.size // 2, rates.size - 1}):
        reference, eig_values = reference_frequencies(m, g, k, rates[index])
        ours.append(np.abs(batched[index] / reference - 1).max())
        theirs.append(np.abs(eig_values / reference - 1).max())
    errors["batched vs ref"] = float(max(ours))
    errors["eig vs ref"] = float(max(theirs))
    if locus:
        tracked = np.sort(results["locus"].branches.imag[:, m.shape[0] :], axis=1)
        errors["locus vs batched"] = float(np.abs(tracked / batched - 1).max())
    if ross is not None and not callable(ross):
        times["ROSS"] = ross
    spread = batched[:, -1] / batched[:, 0]
    return {
        "label": label,
        "n": m.shape[0],
        "N": rates.size,
        "times": times,
        "errors": errors,
        "spread": float(spread.max()),
        "lowest": (float(batched[0, 0]), float(batched[-1, 0])),
    }


def print_rows(rows):
    names = ["batched", "general", "eig loop", "eigvals loop", "locus", "old locus", "ROSS"]
    print("times [s], best of the rounds; ratio = time / batched")
    header = f"{'rotor':<22} {'n':>4} {'N':>4} " + " ".join(f"{name:>13}" for name in names)
    print(header)
    for row in rows:
        cells = []
        for name in names:
            seconds = row["times"].get(name)
            cells.append(f"{'-':>13}" if seconds is None else f"{seconds:>13.4g}")
        print(f"{row['label']:<22} {row['n']:>4} {row['N']:>4} " + " ".join(cells))
        ratios = []
        for name in names:
            seconds = row["times"].get(name)
            text = "-" if seconds is None else f"x{seconds / row['times']['batched']:.1f}"
            ratios.append(f"{text:>13}")
        print(f"{'  ratio':<22} {'':>4} {'':>4} " + " ".join(ratios))
    print()
    print("accuracy (largest relative error over the frequencies)")
    for row in rows:
        errors = ", ".join(f"{key} {value:.1e}" for key, value in row["errors"].items())
        low = row["lowest"]
        print(
            f"{row['label']:<22} {errors}; w_max/w_min up to {row['spread']:.3g}, "
            f"lowest w {low[0]:.4g} -> {low[1]:.4g} rad/s"
        )


def main_benchmark(arguments):
    cases = [
        ("generated small", *small_rotor(), np.linspace(0.0, 1000.0, arguments.speeds)),
        ("generated compressor", *compressor_rotor(), np.linspace(0.0, 1000.0, arguments.speeds)),
        # backward whirl towards 0: the small rotor up to 40 000 rad/s
        ("small, high speed", *small_rotor(), np.linspace(0.0, 4e4, arguments.speeds)),
    ]
    ross = {}
    if arguments.ross_python:  # export now, then time ROSS once a round, interleaved
        _run_ross(arguments.ross_python, "both", arguments.ross, arguments.speeds)
    if arguments.ross and os.path.exists(arguments.ross):
        data = np.load(arguments.ross)
        for name in ("example", "compressor"):
            label = f"ROSS {name}"
            cases.append(
                (label, data[f"{name}_M"], data[f"{name}_G"], data[f"{name}_K"], data["speeds"])
            )
            if arguments.ross_python:
                ross[label] = functools.partial(
                    _run_ross, arguments.ross_python, name, None, arguments.speeds
                )
            else:
                ross[label] = float(data[f"{name}_seconds"])
        timing = "timed in each round" if arguments.ross_python else "timings read"
        print(f"ROSS {data['version']}: matrices from {arguments.ross}, {timing}")
    elif arguments.ross:
        print(f"no ROSS file at {arguments.ross}: ROSS column left out")
    threads = {key: os.environ.get(key) for key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    print(f"threads: {threads}")
    rows = []
    for label, m, g, k, rates in cases:
        rows.append(
            run_case(
                label,
                m,
                g,
                k,
                rates,
                arguments.rounds,
                ross.get(label),
                locus=not arguments.no_locus,
            )
        )
    print_rows(rows)


def _run_ross(python, rotor, out, speeds):
    """Run the ``ross`` subcommand in ROSS's environment; the seconds of `rotor`."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        target = out or os.path.join(folder, "ross.npz")
        command = [python, os.path.abspath(__file__), "ross", "--rotor", rotor]
        command += ["--rounds", "1", "--speeds", str(speeds), "--out", target]
        subprocess.run(command, check=True, stdout=sys.stderr if out is None else None)
        with np.load(target) as data:
            return float(data[f"{'example' if rotor == 'both' else rotor}_seconds"])


def main_ross(arguments):
    """Export the lateral matrices of two ROSS rotors and time ``run_campbell``."""
    import warnings

    warnings.filterwarnings("ignore")
    import ross as rs
    from ross.rotor_assembly import convert_6dof_to_4dof

    example = convert_6dof_to_4dof(rs.rotor_example())
    compressor = rs.compressor_example()
    # undamped, speed-independent bearings (their stiffness at the first tabulated
    # frequency, no cross-coupling); the seals (damped, cross-coupled) left out
    bearings = [
        rs.BearingElement(
            bearing.n,
            kxx=float(np.atleast_1d(bearing.kxx)[0]),
            kyy=float(np.atleast_1d(bearing.kyy)[0]),
            cxx=0,
        )
        for bearing in compressor.bearing_elements
        if type(bearing).__name__ == "BearingElement"
    ]
    compressor = convert_6dof_to_4dof(
        rs.Rotor(compressor.shaft_elements, compressor.disk_elements, bearings)
    )
    speeds = np.linspace(0.0, 1000.0, arguments.speeds)
    out = {"speeds": speeds, "version": rs.__version__}
    rotors = {"example": example, "compressor": compressor}
    if arguments.rotor != "both":
        rotors = {arguments.rotor: rotors[arguments.rotor]}
    for name, rotor in rotors.items():
        m, k, c, g = rotor.M(), rotor.K(0), rotor.C(0), rotor.G()
        assert not np.any(c), "expected an undamped rotor"
        assert np.array_equal(k, rotor.K(1000.0)), "expected speed-independent bearings"
        rotor.run_campbell(speeds[:2])  # warm up
        best = np.inf
        for _ in range(arguments.rounds):
            start = time.perf_counter()
            rotor.run_campbell(speeds)
            best = min(best, time.perf_counter() - start)
        print(f"ROSS {name}: {m.shape[0]} DOF, run_campbell over {speeds.size} speeds {best:.3g} s")
        out.update({f"{name}_M": m, f"{name}_G": g, f"{name}_K": k, f"{name}_seconds": best})
    np.savez(arguments.out, **out)
    print(f"written {arguments.out}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("mode", nargs="?", default="benchmark", choices=["benchmark", "ross"])
    parser.add_argument("--speeds", type=int, default=50)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--ross", default="/work/results/ross_campbell.npz")
    parser.add_argument("--out", default="/work/results/ross_campbell.npz")
    parser.add_argument("--no-locus", action="store_true", help="leave out the locus columns")
    parser.add_argument(
        "--ross-python",
        help="python of an environment with ROSS: export the matrices to --ross and time "
        "run_campbell there once a round, interleaved with the other columns",
    )
    parser.add_argument("--rotor", default="both", choices=["both", "example", "compressor"])
    arguments = parser.parse_args(argv)
    if arguments.mode == "ross":
        main_ross(arguments)
    else:
        main_benchmark(arguments)


if __name__ == "__main__":
    main()
