"""Write a large FE rotor's matrices and a ``model = "files"`` design for it.

    python designs/make_large_rotor.py OUTDIR [--elements N] [--format npz|mtx]
        [--spin-rate W] [--modes R] [--interior-modes N]

The rotor is `workbench.plant.fe_rotor.fe_rotor` (Timoshenko shaft
elements, two disks, two anisotropic bearings, three force stations): with
the default 1250 elements, n = 5004 coordinates. Into OUTDIR go

- ``large_rotor_m``, ``large_rotor_g`` (per unit spin rate: the design's
  ``g = spin_rate x`` it), ``large_rotor_k`` and ``large_rotor_columns``
  (6 force columns ``B_q``), as `scipy.sparse.save_npz` files (``.npz``)
  or Matrix Market (``.mtx``, symmetric storage for m and k);
- ``large_rotor_coordinates.txt``: one ``name unit`` a line;
- ``large_rotor.toml``: the design (four magnetic-bearing force actuators
  by column, both modal laws, the simulation from a static deflection, the
  comparison and the placement on the lowest R modes, and an observer on
  six velocity sensors where the schema allows one: a model of at most
  `FULL_OBSERVER_LIMIT` coordinates, or with ``[reduction]``);
- ``.make_large_rotor.json``: what this script wrote, with checksums.

The matrices are generated, not committed: a 5004-coordinate model's
files are a few MB. The script never deletes or overwrites a file it did
not write: OUTDIR must be new, empty, or hold only this script's previous
output, unchanged since (as its ``.make_large_rotor.json`` records);
each file is written to a new temporary name, then renamed into place.

Above `FULL_OBSERVER_LIMIT` coordinates (or with ``--interior-modes N``)
the design has a ``[reduction]`` table: every command designs on and runs
a Craig-Bampton model of the retained coordinates (actuators, candidates,
sensors) and N fixed-interface modes, the comparison designs on its lowest
R modes and shows the spillover into the others, and the observer's poles
follow the reduced model's frequencies (read by the workbench itself).
"""

import argparse
import hashlib
import json
import math
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
import scipy.io
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from workbench.designs import design_from_data
from workbench.plant.fe_rotor import fe_rotor

NAME = "large_rotor"
MARKER = ".make_large_rotor.json"
GENERATOR = "designs/make_large_rotor.py"

#: Largest n for which the design has an observer of every mode (today's
#: schema: 2n poles) without [reduction]; its poles need all n frequencies.
FULL_OBSERVER_LIMIT = 400

#: Fixed-interface modes of the design's [reduction] (above FULL_OBSERVER_LIMIT).
INTERIOR_MODES = 8

#: Actuators of the design (columns of the columns file) and their limit [N].
ACTUATORS = ("MB1_x", "MB1_y", "MB2_x", "MB2_y")
FORCE_LIMIT = 2000.0

#: Velocity sensors: x and y at the two magnetic bearings and the two disks.
SENSOR_POSITIONS = (0.2, 0.5, 1.0, 1.3)  # [m] along the shaft

DURATION = 1.0  # [s]
TIME_STEP = 5e-4  # [s]
SAMPLE_TIME = 1e-4  # [s], the relays' sampling
DAMPING_RATE = 10.0  # 2 zeta_r w_r [1/s]
OBSERVER_REAL = -40.0  # [1/s]
OBSERVER_FACTOR = 1.05  # observer frequencies: this times the non-spinning ones
DEFLECTION = 1e-3  # [m], the largest displacement of the initial static deflection


class OutputRefused(Exception):
    """OUTDIR holds files this script did not write (or that changed since)."""


def _sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _previous_output(folder):
    """``{name: sha256}`` of this script's earlier files in `folder`; refuse
    anything else there (another file, a changed file, a link, a folder)."""
    if not folder.exists():
        return {}
    if not folder.is_dir():
        raise OutputRefused(f"{folder} exists and is not a folder")
    entries = sorted(os.listdir(folder))
    if not entries:
        return {}
    marker = folder / MARKER
    if MARKER not in entries:
        raise OutputRefused(
            f"{folder} is not empty and holds no {MARKER}: it is not this script's output "
            f"(found {', '.join(entries[:5])}{' ...' if len(entries) > 5 else ''}); "
            "choose a new or empty folder"
        )
    try:
        record = json.loads(marker.read_text(encoding="utf-8"))
        files = dict(record["files"])
        if record.get("generator") != GENERATOR:
            raise ValueError
    except (OSError, ValueError, KeyError, TypeError):
        raise OutputRefused(
            f"{marker} is not this script's record; not touching {folder}"
        ) from None
    for entry in entries:
        if entry == MARKER:
            continue
        path = folder / entry
        if entry not in files:
            raise OutputRefused(
                f"{path} was not written by this script; move it away or choose another folder"
            )
        if path.is_symlink() or not path.is_file():
            raise OutputRefused(f"{path} is not a regular file; not touching {folder}")
        if _sha256(path) != files[entry]:
            raise OutputRefused(
                f"{path} changed since this script wrote it; not overwriting it (move it away)"
            )
    return {name: digest for name, digest in files.items() if name in entries}


def _write_new(folder, name, write):
    """`write(temporary path)`, then rename it to `name` (atomic, no partial files)."""
    temporary = folder / f".{name}.{os.getpid()}.tmp"
    if temporary.exists() or temporary.is_symlink():
        raise OutputRefused(f"{temporary} exists; not touching it")
    try:
        write(temporary)
        os.replace(temporary, folder / name)
    finally:
        if temporary.exists():
            temporary.unlink()
    return _sha256(folder / name)


def _save_matrix(matrix, path, fmt, symmetric):
    if fmt == "npz":
        with open(path, "xb") as handle:
            scipy.sparse.save_npz(handle, scipy.sparse.csr_array(matrix), compressed=True)
    else:
        with open(path, "xb") as handle:
            scipy.io.mmwrite(
                handle,
                scipy.sparse.coo_array(matrix),
                symmetry="symmetric" if symmetric else "general",
                precision=17,
            )


def _frequencies(rotor, count):
    """The lowest `count` non-spinning natural frequencies [rad/s]."""
    if rotor.n <= FULL_OBSERVER_LIMIT or count >= rotor.n - 1:
        values = scipy.linalg.eigvalsh(rotor.k.toarray(), rotor.m.toarray())[:count]
    else:
        values = scipy.sparse.linalg.eigsh(
            scipy.sparse.csc_array(rotor.k),
            k=count,
            M=scipy.sparse.csc_array(rotor.m),
            sigma=0.0,
            which="LM",
            return_eigenvectors=False,
        )
    return np.sqrt(np.sort(values))


def _initial_displacement(rotor):
    """A static deflection: unit forces in x at the first disk, in y at the
    second, scaled to a largest displacement of `DEFLECTION`."""
    force = np.zeros(rotor.n)
    force[rotor.coordinates.index(_node_name(rotor, "x", 0.5))] = 1.0
    force[rotor.coordinates.index(_node_name(rotor, "y", 1.0))] = 1.0
    q = scipy.sparse.linalg.spsolve(scipy.sparse.csc_array(rotor.k), force)
    translations = [i for i, unit in enumerate(rotor.units) if unit == "m"]
    return q * (DEFLECTION / np.abs(q[translations]).max())


def _node_name(rotor, coordinate, position):
    node = int(np.argmin(np.abs(rotor.nodes - position))) + 1
    return f"{coordinate}{node}"


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a TOML basic string
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        number = float(f"{float(value):.12g}") + 0.0
        return repr(number)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return _toml_array(list(value))


def _toml_array(items, width=100, indent="    "):
    parts = [_toml_value(item) for item in items]
    inline = "[" + ", ".join(parts) + "]"
    if len(inline) <= width - 20:
        return inline
    lines, line = [], indent
    for part in parts:
        if len(line) + len(part) + 2 > width and line.strip():
            lines.append(line.rstrip())
            line = indent
        line += part + ", "
    lines.append(line.rstrip())
    return "[\n" + "\n".join(lines) + "\n]"


def _table(name, values, comments=None):
    comments = comments or {}
    lines = [f"[{name}]"] if name else []
    for key, value in values.items():
        line = f"{key} = {_toml_value(value)}"
        if key in comments:
            line += f"  # {comments[key]}"
        lines.append(line)
    return "\n".join(lines)


def reduced_frequencies(blocks, folder, sensors):
    """The frequencies of the design's reduced model: the design so far,
    read by the workbench itself (its paths relative to `folder`), the
    observer's `sensors` retained as they will be."""
    data = tomllib.loads("\n\n".join(blocks) + "\n")
    data["reduction"]["retain"] = sensors
    return design_from_data(data, Path(folder) / f"{NAME}.toml").modes().frequencies


def design_text(rotor, spin_rate, files, modes, interior_modes, folder):
    """The design file's text: with ``[reduction]`` of `interior_modes`
    (0: none, the observer then only for n up to `FULL_OBSERVER_LIMIT`)."""
    n = rotor.n
    full_observer = n <= FULL_OBSERVER_LIMIT and not interior_modes
    count = n if full_observer else modes
    frequencies = _frequencies(rotor, min(count, n))
    q0 = _initial_displacement(rotor)
    amplitude = math.sqrt(float(q0 @ (rotor.k @ q0)))  # sqrt(x^T M x): all modes together
    # a relay of level c w_1 takes about DURATION / 3 to remove the lowest mode's amplitude
    coefficient = math.pi * amplitude / (2.0 * frequencies[0] * DURATION / 3.0)
    sensors = [_node_name(rotor, axis, position) for position in SENSOR_POSITIONS for axis in "xy"]
    header = f"""\
# A large FE rotor read from matrix files (docs/designs.md, the "files" model):
# a 1.5 m steel shaft of 50 mm in {len(rotor.nodes) - 1} Timoshenko elements, two disks
# (at 0.5 m and 1.0 m), two anisotropic bearings (x 10 MN/m, y 15 MN/m) at the ends,
# spinning at {spin_rate:g} rad/s: n = {n} coordinates x<i>, y<i> [m], rx<i>, ry<i> [rad]
# (workbench.plant.fe_rotor.fe_rotor). The g file is per unit spin rate (g = Omega G).
# Four magnetic-bearing force actuators (columns of the columns file), both modal laws,
# the simulation from a static deflection of {DEFLECTION * 1e3:g} mm; the comparison and
# the placement on the lowest {modes} modes.
# Units: SI (kg, N/m, N, m, rad, s, rad/s).
# Generated by designs/make_large_rotor.py -- run it again rather than editing this file.
"""
    blocks = [
        header.rstrip("\n"),
        _table(
            None,
            {
                "name": NAME,
                "description": (
                    f"FE rotor, {len(rotor.nodes) - 1} Timoshenko elements, n = {n}, "
                    "matrices from files"
                ),
            },
        ),
        "# m, g (per unit spin rate), k from files, relative to this file\n"
        + _table(
            "plant",
            {
                "model": "files",
                "m": files["m"],
                "g": files["g"],
                "k": files["k"],
                "spin_rate": spin_rate,
                "coordinates": files["coordinates"],
            },
            {
                "spin_rate": "[rad/s]: g = spin_rate x the g file",
                "coordinates": "one 'name unit' a line",
            },
        ),
        "# candidate actuator columns B_q: unit forces at three stations\n"
        + _table(
            "plant.columns",
            {"file": files["columns"], "names": list(rotor.column_names), "units": "N"},
        ),
        "# Eq. (16): Z_r = -rate_r eta_r, rate_r = 2 zeta_r w_r [1/s]\n"
        + _table("laws.damping", {"kind": "modal_damping", "rates": DAMPING_RATE}),
        "# Eq. (19): Z_r = -+k_r / w_r outside the deadband d_r, k_r = c_r w_r^2\n"
        + _table(
            "laws.relay",
            {
                "kind": "relay",
                "gain_coefficients": coefficient,
                "deadbands": 0.01 * amplitude,
            },
        ),
        "# x(0) = [q'(0); q(0)]: at rest, the static deflection under forces at the disks\n"
        + _table(
            "simulation",
            {
                "initial_state": np.concatenate([np.zeros(n), q0]),
                "duration": DURATION,
                "time_step": TIME_STEP,
                "band": 0.02 * amplitude,
            },
            {"band": "on each mode's amplitude sqrt(xi_r^2 + eta_r^2)"},
        ),
    ]
    observer = {
        "sensors": sensors,
        "poles": [[OBSERVER_REAL, OBSERVER_FACTOR * w] for w in frequencies],
        "dt": SAMPLE_TIME * 5,
    }
    observer_comment = (
        "# velocity sensors; observer poles [re, im] = re -+ i im, "
        f"{OBSERVER_FACTOR:g} x the non-spinning frequencies [1/s]\n"
    )
    actuators = [
        _table(f"actuators.{name}", {"column": name, "limit": FORCE_LIMIT}) for name in ACTUATORS
    ]
    blocks.append(
        "# force actuators: the columns of [plant.columns] (unit N); limit |F| [N]\n"
        + "\n\n".join(actuators)
    )
    blocks.append(
        "# workbench compare and report: relay sample time [s], spillover study\n"
        + _table(
            "comparison",
            {"sample_time": SAMPLE_TIME, "designed_modes": modes},
            {"designed_modes": "designs on the lowest modes only"},
        )
    )
    blocks.append(
        "# workbench place: candidates are the file's columns (no other candidates given)\n"
        + _table(
            "placement",
            {"count": len(ACTUATORS), "criterion": "gramian", "designed_modes": modes},
        )
    )
    if interior_modes:
        blocks.append(
            "# every command designs on and runs a Craig-Bampton model (docs/designs.md): the\n"
            "# coordinates the actuators, candidates and sensors name, and the lowest interior\n"
            "# modes with those held; the laws act on its modes, the comparison designs on the\n"
            f"# lowest {modes} and shows the spillover into the others\n"
            + _table("reduction", {"modes": interior_modes})
        )
    if full_observer or interior_modes:
        observer["poles"] = [
            [OBSERVER_REAL, OBSERVER_FACTOR * w]
            for w in (
                frequencies if full_observer else reduced_frequencies(blocks, folder, sensors)
            )
        ]
        blocks.append(observer_comment + _table("observer", observer))
    text = "\n\n".join(blocks) + "\n"
    tomllib.loads(text)  # a layout bug would show here, not in the workbench
    return text


def write(folder, elements=1250, fmt="npz", spin_rate=250.0, modes=8, interior_modes=None):
    """Write the files into `folder` (see the module docstring); returns the design's path."""
    folder = Path(folder)
    if fmt not in ("npz", "mtx"):
        raise ValueError(f"format must be 'npz' or 'mtx'; got {fmt!r}")
    if not 1 <= modes:
        raise ValueError(f"modes must be positive; got {modes}")
    previous = _previous_output(folder)
    rotor = fe_rotor(elements)
    if modes > rotor.n:
        raise ValueError(f"modes must be at most n = {rotor.n}; got {modes}")
    folder.mkdir(parents=True, exist_ok=True)
    record = {"generator": GENERATOR, "files": dict(previous)}

    def save(name, writer):
        record["files"][name] = _write_new(folder, name, writer)
        # the record first lists a file once it is complete: a crash leaves no stranger
        _write_record(folder, record)

    files = {}
    for key, matrix, symmetric in (
        ("m", rotor.m, True),
        ("g", rotor.G, False),
        ("k", rotor.k, True),
        ("columns", rotor.columns, False),
    ):
        name = f"{NAME}_{key}.{fmt}"
        files[key] = name
        save(name, lambda path, a=matrix, s=symmetric: _save_matrix(a, path, fmt, s))
    files["coordinates"] = f"{NAME}_coordinates.txt"
    lines = "".join(
        f"{name} {unit}\n" for name, unit in zip(rotor.coordinates, rotor.units, strict=True)
    )
    save(files["coordinates"], lambda path: _write_text(path, lines))
    if interior_modes is None:
        interior_modes = INTERIOR_MODES if rotor.n > FULL_OBSERVER_LIMIT else 0
    text = design_text(rotor, spin_rate, files, modes, interior_modes, folder)
    design = f"{NAME}.toml"
    save(design, lambda path: _write_text(path, text))
    return folder / design


def _write_text(path, text):
    with open(path, "x", encoding="utf-8") as handle:
        handle.write(text)


def _write_record(folder, record):
    marker = folder / MARKER
    temporary = folder / f".{MARKER}.{os.getpid()}.tmp"
    with open(temporary, "x", encoding="utf-8") as handle:
        json.dump(record, handle, indent=1, sort_keys=True)
        handle.write("\n")
    os.replace(temporary, marker)


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Write a large FE rotor's matrices and a model = 'files' design."
    )
    parser.add_argument("outdir", type=Path, help="new, empty, or this script's earlier output")
    parser.add_argument(
        "--elements", type=int, default=1250, help="shaft elements (n = 4 (N + 1); default 1250)"
    )
    parser.add_argument("--format", choices=("npz", "mtx"), default="npz")
    parser.add_argument("--spin-rate", type=float, default=250.0, help="[rad/s] (default 250)")
    parser.add_argument(
        "--modes", type=int, default=8, help="designed modes r of the spillover study (8)"
    )
    parser.add_argument(
        "--interior-modes",
        type=int,
        help=f"[reduction] modes (default {INTERIOR_MODES} above n = {FULL_OBSERVER_LIMIT}, "
        "else 0: no reduction)",
    )
    args = parser.parse_args(argv)
    try:
        path = write(
            args.outdir, args.elements, args.format, args.spin_rate, args.modes, args.interior_modes
        )
    except (OutputRefused, ValueError, OSError) as error:
        print(f"make_large_rotor.py: {error}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
