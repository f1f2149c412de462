"""Run files exported for viewers and other codes: extended XYZ, LAMMPS dump, H5MD.

Every writer reads frames through `packings.io.iter_frames` and takes the frame indices
from `parse_frame_spec`. Units are the engine's (dimensionless; see `UNIT_SYSTEM`); H5MD
labels them with MDAnalysis's base units (`H5MD_UNITS`), which it then reads unchanged.
Text formats go to a path (written as PATH.part, renamed when complete) or to an open text
stream such as stdout.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TextIO

import h5py
import numpy as np

from packings import __version__
from packings.io import contact_counts, iter_frames, n_frames, read_meta, read_series

# the format of each extension; `--format` chooses when the name has none (or is "-")
FORMATS = ("xyz", "dump", "h5md")
TEXT_FORMATS = ("xyz", "dump")
EXTENSIONS = {".xyz": "xyz", ".extxyz": "xyz", ".dump": "dump", ".lammpstrj": "dump",
              ".h5md": "h5md"}

# The particle type name in XYZ and dump files. "X" is the dummy-atom symbol: ASE reads it as
# atomic number 0 and OVITO as a plain type, so no reader takes a grain for an element (a
# symbol such as "P" would be read as phosphorus, with its mass and radius).
SPECIES = "X"

UNIT_SYSTEM = ("dimensionless engine units: length = mean diameter d; mass = rho d^3 with "
               "density rho = 1 (a sphere of diameter d has mass pi/6); time = sqrt(rho d^3 / "
               "k_n) with normal stiffness k_n = 1; force = k_n d")

_FRAME_SPEC_HELP = ("allowed: all, K, A:B, A:B:S (Python slices, negative from the end) or a "
                    "comma-separated list of these")


class ExportError(ValueError):
    """A bad export request (format, frame spec, output); its message is one line."""


# ---- choosing frames and format ---------------------------------------------------------------
def parse_frame_spec(spec: str, count: int) -> list[int]:
    """Frame indices (0..count-1, in the order given) of a spec: `all`, `K`, `A:B`, `A:B:S`,
    negative from the end, or a comma-separated list of these; `A:B` stops before B."""
    text = spec.strip()
    if count == 0:
        raise ExportError("the run file has no complete frame to export")
    if text == "all":
        return list(range(count))
    picked: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        try:
            fields = [int(f) if f.strip() else None for f in part.split(":")]
        except ValueError:
            fields = []
        if not part or not 1 <= len(fields) <= 3:
            raise ExportError(f"frame spec {spec!r}: {part!r} is not a frame or range; "
                              f"{_FRAME_SPEC_HELP}")
        if len(fields) == 1:
            k = fields[0]
            if not -count <= k < count:
                raise ExportError(f"frame spec {spec!r}: frame {k} out of range for {count} "
                                  f"frame(s) (allowed {-count}..{count - 1})")
            picked.append(k % count)
            continue
        if len(fields) == 3 and fields[2] == 0:
            raise ExportError(f"frame spec {spec!r}: step 0 in {part!r}; allowed: a non-zero step")
        chosen = range(count)[slice(*fields)]
        if not chosen:
            raise ExportError(f"frame spec {spec!r}: {part!r} selects none of the {count} "
                              f"frame(s) (0..{count - 1})")
        picked.extend(chosen)
    return picked


def output_format(output: str, fmt: str | None = None) -> str:
    """The format to write: `fmt` when given, else the one of the output's extension."""
    if fmt is not None:
        if fmt not in FORMATS:
            raise ExportError(f"format {fmt!r} unknown; allowed: {', '.join(FORMATS)}")
        if output == "-" and fmt not in TEXT_FORMATS:
            raise ExportError(f"format {fmt!r} is binary and cannot go to stdout (-o -); "
                              f"allowed there: {', '.join(TEXT_FORMATS)}")
        return fmt
    if output == "-":
        raise ExportError(f"-o - (stdout) needs --format; allowed: {', '.join(TEXT_FORMATS)}")
    ext = Path(output).suffix.lower()
    if ext not in EXTENSIONS:
        raise ExportError(f"{output}: extension {ext or '(none)'!r} unknown; allowed: "
                          f"{', '.join(EXTENSIONS)} (or --format {'/'.join(FORMATS)})")
    return EXTENSIONS[ext]


@contextlib.contextmanager
def _text_sink(output: str | Path | TextIO):
    """An open text stream for `output`: itself if a stream, stdout for "-", else a file written
    as OUTPUT.part and renamed when complete (a failed export leaves no partial file)."""
    if hasattr(output, "write"):
        yield output
        return
    if str(output) == "-":
        yield sys.stdout
        sys.stdout.flush()
        return
    path = Path(output)
    tmp = path.with_name(path.name + ".part")
    try:
        with open(tmp, "w") as fh:
            yield fh
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def _contacts_per_particle(frame: dict) -> np.ndarray:
    counts = np.zeros(frame["x"].shape[0], dtype=np.int64)
    con = frame["contacts"]
    if len(con):
        np.add.at(counts, con["i"].to_numpy(), 1)
        np.add.at(counts, con["j"].to_numpy(), 1)
    return counts


# ---- extended XYZ -----------------------------------------------------------------------------
def write_extxyz_frame(frame: dict, fh: TextIO) -> None:
    """One frame (as `read_frame` returns it) as an extended XYZ block: species, pos, diameter,
    radius, velo, omega, force (total force on the particle), contacts (count per particle);
    the box as Lattice, periodic, with Time, step, strain and phi in the comment line."""
    x = frame["x"]
    n = x.shape[0]
    box = float(frame["L"])
    header = (f'Lattice="{box:.17g} 0 0 0 {box:.17g} 0 0 0 {box:.17g}" Origin="0 0 0" '
              'Properties=species:S:1:pos:R:3:diameter:R:1:radius:R:1:velo:R:3:omega:R:3:'
              f'force:R:3:contacts:I:1 pbc="T T T" Time={frame["t"]:.17g} '
              f'step={int(frame["step"])} strain={frame["strain"]:.17g} phi={frame["phi"]:.17g}')
    fh.write(f"{n}\n{header}\n")
    d = frame["d"]
    table = np.column_stack([x, d, 0.5 * d, frame["v"], frame["omega"], frame["force"],
                             _contacts_per_particle(frame)])
    np.savetxt(fh, table, fmt=f"{SPECIES} " + " ".join(["%.17g"] * 14) + " %d")


def write_extxyz_trajectory(run: str | Path, output: str | Path | TextIO,
                            frames: Sequence[int] | None = None) -> int:
    """The frames of a run (default all) as one multi-frame extended XYZ file (or stream);
    returns the number of frames written."""
    written = 0
    with _text_sink(output) as fh:
        for frame in iter_frames(run, frames):
            write_extxyz_frame(frame, fh)
            written += 1
    return written


# ---- LAMMPS dump ------------------------------------------------------------------------------
_DUMP_ATOM_COLUMNS = ("id type x y z radius vx vy vz omegax omegay omegaz fx fy fz "
                      "tqx tqy tqz contacts")
# The two particle-id columns carry the names of OVITO's standard bond property "Particle
# Identifiers" (components 1, 2) without the space: OVITO's desktop mapping dialog fills
# them in by itself (its manual says so). Its Python `load` maps none: README.md gives `columns=`.
_DUMP_CONTACT_COLUMNS = "index ParticleIdentifiers.1 ParticleIdentifiers.2 fn ft sliding"


def contacts_path(output: str | Path) -> Path:
    """The companion contact file of a dump: RUN.dump -> RUN.contacts.dump."""
    path = Path(output)
    return path.with_name(f"{path.stem}.contacts{path.suffix}")


def _dump_header(fh: TextIO, frame: dict, count_label: str, count: int) -> None:
    box = float(frame["L"])
    fh.write(f"ITEM: TIMESTEP\n{int(frame['step'])}\nITEM: NUMBER OF {count_label}\n{count}\n"
             f"ITEM: BOX BOUNDS pp pp pp\n" + f"0 {box:.17g}\n" * 3)


def _write_dump_frame(frame: dict, atoms: TextIO, contacts: TextIO | None) -> None:
    n = frame["x"].shape[0]
    _dump_header(atoms, frame, "ATOMS", n)
    atoms.write(f"ITEM: ATOMS {_DUMP_ATOM_COLUMNS}\n")
    table = np.column_stack([np.arange(1, n + 1), np.ones(n), frame["x"], 0.5 * frame["d"],
                             frame["v"], frame["omega"], frame["force"], frame["torque"],
                             _contacts_per_particle(frame)])
    np.savetxt(atoms, table, fmt="%d %d " + " ".join(["%.17g"] * 16) + " %d")
    if contacts is None:
        return
    con = frame["contacts"]
    m = len(con)
    _dump_header(contacts, frame, "ENTRIES", m)
    contacts.write(f"ITEM: ENTRIES {_DUMP_CONTACT_COLUMNS}\n")
    # particle ids are 1-based as in the atom dump (LAMMPS's convention)
    table = np.column_stack([np.arange(1, m + 1), con["i"].to_numpy() + 1,
                             con["j"].to_numpy() + 1, con["fn"].to_numpy(),
                             con["ft"].to_numpy(), con["sliding"].to_numpy()])
    np.savetxt(contacts, table.reshape(m, 6), fmt="%d %d %d %.17g %.17g %d")


def write_lammps_dump(run: str | Path, output: str | Path | TextIO,
                      frames: Sequence[int] | None = None,
                      contacts: str | Path | TextIO | None = "auto") -> int:
    """The frames of a run as a LAMMPS `dump custom` trajectory (columns `_DUMP_ATOM_COLUMNS`:
    id from 1, type 1, radius, velocities, angular velocities, force, torque, contact count)
    and a `dump local`-style contact file (`_DUMP_CONTACT_COLUMNS`: the two particle ids, f_n,
    |f_t|, sliding 0/1), by default `contacts_path(output)`; None: no contact file (the
    default when `output` is a stream). Returns the number of frames written."""
    if isinstance(contacts, str) and contacts == "auto":
        streaming = hasattr(output, "write") or str(output) == "-"
        contacts = None if streaming else contacts_path(output)
    written = 0
    with contextlib.ExitStack() as stack:
        atoms = stack.enter_context(_text_sink(output))
        local = None if contacts is None else stack.enter_context(_text_sink(contacts))
        for frame in iter_frames(run, frames):
            _write_dump_frame(frame, atoms, local)
            written += 1
    return written


# ---- H5MD -------------------------------------------------------------------------------------
# The particle group's name: MDAnalysis builds a topology from an H5MD file alone only from
# /particles/trajectory (the name its own writer uses), so `Universe("run.h5md")` needs it.
H5MD_PARTICLES = "particles/trajectory"

# H5MD `unit` labels of the particle data. MDAnalysis's reader, by default, converts to its base
# units (Angstrom, ps) and refuses data without a label or with one outside its table; labelling
# the engine's numbers with those base units makes it read them unchanged. They are labels, not
# physics: 1 Angstrom = 1 mean diameter d, 1 ps = 1 engine time unit, 1 kJ mol-1 Angstrom-1 =
# 1 engine force unit k_n d (see `UNIT_SYSTEM`).
H5MD_UNITS = {"length": "Angstrom", "time": "ps", "velocity": "Angstrom ps-1",
              "angular_velocity": "ps-1", "force": "kJ mol-1 Angstrom-1", "torque": "kJ mol-1"}
H5MD_UNIT_LABELS = ("the unit attributes are MDAnalysis's base units used as labels, so that it "
                    "reads the numbers unchanged: 1 Angstrom = 1 mean diameter d, 1 ps = 1 time "
                    "unit, 1 kJ mol-1 Angstrom-1 = 1 force unit k_n d, 1 kJ mol-1 = k_n d^2")

# the frame scalars written per frame under /observables (MDAnalysis puts them in `ts.data`)
_FRAME_OBSERVABLES = {"phi": np.float64, "strain": np.float64, "stage": np.int64}


def _h5md_header(f: h5py.File, meta: dict) -> None:
    h5md = f.create_group("h5md")
    h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
    h5md.create_group("author").attrs["name"] = "packings export"
    creator = h5md.create_group("creator")
    creator.attrs["name"] = "packings"
    creator.attrs["version"] = str(meta.get("version", __version__))
    units = h5md.create_group("modules/units")
    units.attrs["version"] = np.array([1, 0], dtype=np.int32)
    units.attrs["system"] = f"{UNIT_SYSTEM}; {H5MD_UNIT_LABELS}"


def _time_dependent(group: h5py.Group, name: str, shape: tuple, dtype,
                    step: h5py.Dataset, time: h5py.Dataset, unit: str | None = None):
    """An H5MD time-dependent element `name` with a `value` dataset of `shape` (labelled `unit`);
    its `step` and `time` are hard links to the given datasets (one copy shared by all
    per-frame elements)."""
    element = group.create_group(name)
    value = element.create_dataset("value", shape=shape, dtype=dtype)
    if unit is not None:
        value.attrs["unit"] = unit
    element["step"] = step
    element["time"] = time
    return value


def write_h5md(run: str | Path, output: str | Path, frames: Sequence[int] | None = None) -> int:
    """The frames of a run as an H5MD 1.1 file, which `MDAnalysis.Universe(output)` opens with
    no other argument. Layout:
      /h5md                       version [1, 1], author, creator, modules/units (the unit system,
                                  stated once: `UNIT_SYSTEM`, and what the unit labels mean)
      /particles/trajectory/box   dimension 3, boundary periodic x3, edges time-dependent (F, 3)
      /particles/trajectory/{position, velocity, angular_velocity, force, torque}   step, time,
                                  value (F, N, 3); `unit` labels on value and time: `H5MD_UNITS`
      /particles/trajectory/{id, species, radius}   time-independent (N,)
      /observables/{phi, strain, stage}   the exported frames' own values, step, time (F,):
                                  one row per frame, as readers of /observables expect
      /packings/series/<column>   the run's series, step, time, value (one row per output time,
                                  not per frame: outside /observables, where MDAnalysis would
                                  give each frame the row of its index)
      /packings/contacts          the contacts of the exported frames concatenated: i, j (from 0,
                                  as in the run file), fn, ft (M, 3), branch (M, 3), spring (M, 3)
                                  (the tangential spring), sliding; step, time, start, count (F,)
                                  locate each frame's rows
    All datasets are contiguous, sized to the data. Returns the number of frames written."""
    picks = list(range(n_frames(run))) if frames is None else list(frames)
    if not picks:
        raise ExportError(f"{run}: no frame to write to {output}")
    counts = contact_counts(run)[picks]  # sizes every dataset before the first frame is read
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    meta = read_meta(run)
    path = Path(output)
    tmp = path.with_name(path.name + ".part")
    try:
        with h5py.File(tmp, "w") as f:
            _h5md_header(f, meta)
            _write_h5md_frames(f, run, int(meta["n_particles"]), picks, starts,
                               int(counts.sum()))
            _write_h5md_series(f, run)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return len(picks)


def _write_h5md_frames(f: h5py.File, run, n: int, picks: list[int], starts: np.ndarray,
                       total_contacts: int) -> None:
    n_out = len(picks)
    part = f.create_group(H5MD_PARTICLES)
    box = part.create_group("box")
    box.attrs["dimension"] = np.int32(3)
    box.attrs["boundary"] = np.array([b"periodic"] * 3, dtype="S8")
    steps = part.create_dataset("position/step", shape=(n_out,), dtype=np.int64)
    times = part.create_dataset("position/time", shape=(n_out,), dtype=np.float64)
    times.attrs["unit"] = H5MD_UNITS["time"]  # one dataset, hard-linked as every element's time
    position = part["position"].create_dataset("value", shape=(n_out, n, 3), dtype=np.float64)
    position.attrs["unit"] = H5MD_UNITS["length"]
    edges = _time_dependent(box, "edges", (n_out, 3), np.float64, steps, times,
                            H5MD_UNITS["length"])
    vectors = {key: _time_dependent(part, name, (n_out, n, 3), np.float64, steps, times,
                                    H5MD_UNITS[name])
               for key, name in (("v", "velocity"), ("omega", "angular_velocity"),
                                 ("force", "force"), ("torque", "torque"))}
    observables = {name: _time_dependent(f.require_group("observables"), name, (n_out,), dtype,
                                         steps, times)
                   for name, dtype in _FRAME_OBSERVABLES.items()}
    part.create_dataset("id", data=np.arange(n, dtype=np.int64))
    part.create_dataset("species", data=np.zeros(n, dtype=np.int32))
    con = f.create_group("packings/contacts")
    con["step"], con["time"] = steps, times
    con.create_dataset("start", data=starts)
    con.create_dataset("count", shape=(n_out,), dtype=np.int64)
    shapes = {"i": ((), np.int64), "j": ((), np.int64), "fn": ((), np.float64),
              "ft": ((3,), np.float64), "branch": ((3,), np.float64),
              "spring": ((3,), np.float64), "sliding": ((), np.bool_)}
    columns = {name: con.create_dataset(name, shape=(total_contacts, *tail), dtype=dtype)
               for name, (tail, dtype) in shapes.items()}
    for k, frame in enumerate(iter_frames(run, picks)):
        if k == 0:
            radius = part.create_dataset("radius", data=0.5 * frame["d"])
            radius.attrs["unit"] = H5MD_UNITS["length"]
        steps[k], times[k] = frame["step"], frame["t"]
        position[k] = frame["x"]
        edges[k] = np.full(3, float(frame["L"]))
        for key, value in vectors.items():
            value[k] = frame[key]
        for name, value in observables.items():
            value[k] = frame[name]
        c = frame["contacts"]
        m = len(c)
        con["count"][k] = m
        if not m:
            continue
        # contacts keep the run file's numbering: i, j from 0
        rows = slice(int(starts[k]), int(starts[k]) + m)
        tables = {"i": c["i"], "j": c["j"], "fn": c["fn"], "ft": c[["ftx", "fty", "ftz"]],
                  "branch": c[["bx", "by", "bz"]], "spring": c[["sx", "sy", "sz"]],
                  "sliding": c["sliding"]}
        for name, table in tables.items():
            columns[name][rows] = table.to_numpy()


def _write_h5md_series(f: h5py.File, run) -> None:
    """The series as H5MD time-dependent elements under /packings/series, one per column; its
    step and time are stored once (in the first element) and hard-linked into the others."""
    series = read_series(run)
    group = f.create_group("packings/series")
    rows = len(series)
    step = series["step"].to_numpy(np.int64) if "step" in series else np.arange(rows)
    time = series["t"].to_numpy(np.float64) if "t" in series else np.full(rows, np.nan)
    shared = None
    for name in series.columns:
        if name in ("step", "t"):
            continue
        element = group.create_group(name)
        element.create_dataset("value", data=series[name].to_numpy())
        if shared is None:
            shared = (element.create_dataset("step", data=step),
                      element.create_dataset("time", data=time))
            shared[1].attrs["unit"] = H5MD_UNITS["time"]
        else:
            element["step"], element["time"] = shared


# ---- one entry point for the CLI --------------------------------------------------------------
def describe_frames(picks: Sequence[int]) -> str:
    """The frame indices as written, in order: runs of consecutive indices as A..B, the rest one
    by one (`[0, 8]` -> "0, 8"; `[0, 1, 2, 5]` -> "0..2, 5"); a long list keeps its ends."""
    parts: list[str] = []
    run_start = 0
    for k in range(1, len(picks) + 1):
        if k < len(picks) and picks[k] == picks[k - 1] + 1:
            continue
        first, last = picks[run_start], picks[k - 1]
        parts.append(str(first) if first == last else f"{first}..{last}")
        run_start = k
    if len(parts) > 8:
        parts = [*parts[:4], "...", *parts[-3:]]
    return ", ".join(parts)


def export_run(run: str | Path, output: str, fmt: str, frames: Iterable[int]) -> str:
    """Write `frames` of `run` to `output` ("-": stdout) in `fmt`; returns a one-line summary of
    what was written (for stderr when the data went to stdout)."""
    picks = list(frames)
    extra = ""
    if fmt == "xyz":
        write_extxyz_trajectory(run, output, picks)
    elif fmt == "dump":
        write_lammps_dump(run, output, picks)
        extra = (" (no contact file: stdout holds one stream; it needs -o FILE)" if output == "-"
                 else f", contacts in {contacts_path(output)}")
    else:
        write_h5md(run, output, picks)
    span = (f"frame {picks[0]}" if len(picks) == 1
            else f"{len(picks)} frames ({describe_frames(picks)})")
    return f"{'stdout' if output == '-' else output}: {fmt}, {span}{extra}"
