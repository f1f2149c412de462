"""HDF5 run files: one per run, series + frames, written so that a killed run stays readable.

Layout (all float64 unless noted; units: mean diameter, density 1, k_n = 1):
  /              attrs: scene (YAML), effects (JSON), dt, tc_min, n_particles, version, units
  /particles/d   diameters (N,)
  /series/<col>  one row per output time (see packings.dem.engine.SERIES_COLUMNS)
  /frames/<x>    per frame: step, t, strain, L, L0, phi, stage, reason; x, v, omega, force,
                 torque (F, N, 3); virial (F, N); contact_start, contact_count (F,) into
                 /contacts
  /contacts/<x>  concatenated over frames: i, j (int64), fn, ft (M, 3), branch (M, 3),
                 spring (M, 3), sliding (bool)
The file is opened in SWMR mode after its datasets are created and flushed after every frame,
so a run killed at any point leaves a file readable up to its last flushed frame.
"""

from __future__ import annotations

import errno
import json
import os
import re
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from packings import __version__

UNITS = "length: mean diameter; mass: density * diameter^3 (rho = 1); stiffness: k_n = 1"
_INT_SERIES = {"step", "stage", "n_contacts"}
_FRAME_SCALARS = {"step": np.int64, "t": np.float64, "strain": np.float64, "L": np.float64,
                  "L0": np.float64, "phi": np.float64, "stage": np.int64}
_FRAME_ARRAYS = ("x", "v", "omega", "force", "torque")
_CONTACT_ARRAYS = {"i": (np.int64, ()), "j": (np.int64, ()), "fn": (np.float64, ()),
                   "ft": (np.float64, (3,)), "branch": (np.float64, (3,)),
                   "spring": (np.float64, (3,)), "sliding": (np.bool_, ())}
# Chunk shapes of the growing datasets. HDF5 allocates whole chunks, so a chunk far larger than
# the data made a small run file large (30 particles, 3 frames: 2.4 MB, mostly empty chunks).
# Chunks hold a few hundred series rows, a few frames of scalars, one frame of a per-particle
# array and about one frame of contacts (C N / 2 <= ~3 N contacts per frame).
_SERIES_CHUNK_ROWS = 128
_FRAME_CHUNK_ROWS = 16


def _contact_chunk_rows(n_particles: int) -> int:
    return int(np.clip(4 * n_particles, 64, 16384))


class RunFileError(OSError):
    """A run file that is missing, truncated or not a packings run."""


class OutputWriteError(OSError):
    """Writing a run's files failed (a full disk, a quota, an I/O error). The run stops there;
    what it had written and checkpointed before is kept, and the same command continues from the
    last checkpoint once the cause is gone."""

    def __init__(self, path: str | Path, reason: str, code: int | None = None):
        super().__init__(code, f"cannot write {path}: {reason}")
        self.path, self.reason = Path(path), reason

    def __str__(self) -> str:
        return self.strerror


# Free space kept beyond a write's own bytes: HDF5's metadata and a new chunk land in unknown
# places, and a write that fails half-way inside HDF5 can leave the file unreadable, so writes
# are refused while they would still fit rather than tried until the disk is full.
SPACE_RESERVE_BYTES = 1 << 18


def _reason(exc: BaseException) -> tuple[str, int | None]:
    """The OS error behind an h5py exception (h5py puts errno in the text, not in .errno)."""
    code = getattr(exc, "errno", None)
    found = re.search(r"errno = (\d+)", str(exc))
    if found:
        code = int(found.group(1))
    if code:
        return os.strerror(code), code
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0], None


def free_bytes(folder: str | Path) -> int:
    st = os.statvfs(folder)
    return st.f_bavail * st.f_frsize


def ensure_space(path: str | Path, nbytes: int) -> None:
    """Raise OutputWriteError (ENOSPC) unless `nbytes` plus the reserve fit beside `path`."""
    path = Path(path)
    free = free_bytes(path.parent)
    need = int(nbytes) + SPACE_RESERVE_BYTES
    if free < need:
        raise OutputWriteError(path, f"no space left on device ({free / 1e6:.2f} MB free, "
                               f"{need / 1e6:.2f} MB needed)", errno.ENOSPC)


class HDF5Sink:
    """Writes a run; series rows are buffered and flushed with every frame (and every 30 s)."""

    def __init__(self, path: str | Path, series_columns: tuple[str, ...], flush_every_s=30.0):
        # written as RUN.h5.part and renamed only when complete: a partial file is never
        # mistaken for a result (and stays readable up to its last flushed frame)
        self.final_path = Path(path)
        self.path = self.final_path.with_name(self.final_path.name + ".part")
        self.columns = tuple(series_columns)
        self.flush_every_s = flush_every_s
        self.buffer: list[dict] = []
        self.file: h5py.File | None = None
        self.n_frames = 0
        self.n_contacts = 0
        self.n_rows = 0
        self.last_flush = time.monotonic()
        self.broken = False  # a write failed: the open file is only closed, never written again
        # a failure HDF5 reported only while freeing a buffer: (reason, errno)
        self.deferred: tuple[str, int | None] | None = None
        self._previous_hook = None  # (unraisablehook, excepthook) while the file is open

    def _watch_deferred_failures(self) -> None:
        """HDF5 writes cached chunks when it evicts them, and h5py reports a failure there
        only as an 'exception ignored' while freeing an object (one per chunk, hundreds on a full
        disk). Such reports about this file mark the sink broken (the next write raises
        OutputWriteError) instead of being printed."""
        previous, previous_except = sys.unraisablehook, sys.excepthook
        name = self.path.name

        def ours(exc) -> bool:
            text = str(exc)
            if "file write failed" in text and name in text:
                if self.deferred is None:
                    self.deferred = _reason(exc)
                return True
            return False

        def hook(info):
            if not ours(info.exc_value):
                previous(info)

        def except_hook(kind, value, tb):  # Cython prints the traceback through it first
            if not ours(value):
                previous_except(kind, value, tb)

        self._previous_hook = (previous, previous_except)
        sys.unraisablehook, sys.excepthook = hook, except_hook

    def _check_deferred(self) -> None:
        if self.deferred is not None:
            self.broken = True
            raise OutputWriteError(self.path, *self.deferred)

    def _failed(self, exc: BaseException) -> OutputWriteError:
        self.broken = True
        if isinstance(exc, OutputWriteError):
            return exc
        reason, code = _reason(exc)
        return OutputWriteError(self.path, reason, code)

    def _frame_bytes(self, n_contacts: int) -> int:
        """An upper bound of what one frame adds to the file (with a new chunk of every
        contact dataset)."""
        n = self.n_particles
        per_contact = sum(np.dtype(t).itemsize * int(np.prod(tail))
                          for t, tail in _CONTACT_ARRAYS.values())
        chunk = _contact_chunk_rows(n) * per_contact
        return 6 * 3 * 8 * n + n_contacts * per_contact + 2 * chunk + 4096

    def _series_bytes(self) -> int:
        """An upper bound of what flushing the buffered series rows adds (new chunks too)."""
        return 8 * len(self.columns) * (len(self.buffer) + 2 * _SERIES_CHUNK_ROWS)

    def start(self, meta: dict, d: np.ndarray) -> None:
        try:
            self._start(meta, d)
        except (OSError, RuntimeError) as exc:
            # a file created (or emptied) here holds nothing yet; one the space check refused
            # to replace is left as it was
            if self.file is not None:
                self._close_quietly()
                self.path.unlink(missing_ok=True)
            elif self.path.exists() and self.path.stat().st_size == 0:
                self.path.unlink()
            raise self._failed(exc) from None

    def _start(self, meta: dict, d: np.ndarray) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.n_particles = int(d.shape[0])
        ensure_space(self.path, self._frame_bytes(0))
        f = h5py.File(self.path, "w", libver="latest")
        self.file = f
        if self._previous_hook is None:
            self._watch_deferred_failures()
        n = d.shape[0]
        for key, value in meta.items():
            f.attrs[key] = value if not isinstance(value, dict) else json.dumps(value)
        f.attrs["version"] = __version__
        f.attrs["units"] = UNITS
        f.attrs["n_particles"] = n
        f.create_dataset("particles/d", data=d)
        for col in self.columns:
            dtype = np.int64 if col in _INT_SERIES else np.float64
            f.create_dataset(f"series/{col}", shape=(0,), maxshape=(None,), dtype=dtype,
                             chunks=(_SERIES_CHUNK_ROWS,))
        for name, dtype in _FRAME_SCALARS.items():
            f.create_dataset(f"frames/{name}", shape=(0,), maxshape=(None,), dtype=dtype,
                             chunks=(_FRAME_CHUNK_ROWS,))
        f.create_dataset("frames/reason", shape=(0,), maxshape=(None,), dtype="S48",
                         chunks=(_FRAME_CHUNK_ROWS,))
        for name in ("contact_start", "contact_count"):
            f.create_dataset(f"frames/{name}", shape=(0,), maxshape=(None,), dtype=np.int64,
                             chunks=(_FRAME_CHUNK_ROWS,))
        for name in _FRAME_ARRAYS:
            f.create_dataset(f"frames/{name}", shape=(0, n, 3), maxshape=(None, n, 3),
                             dtype=np.float64, chunks=(1, n, 3))
        f.create_dataset("frames/virial", shape=(0, n), maxshape=(None, n), dtype=np.float64,
                         chunks=(1, n))
        contact_rows = _contact_chunk_rows(n)
        for name, (dtype, tail) in _CONTACT_ARRAYS.items():
            f.create_dataset(f"contacts/{name}", shape=(0, *tail), maxshape=(None, *tail),
                             dtype=dtype, chunks=(contact_rows, *tail))
        f.swmr_mode = True

    def resume(self, counters: dict) -> None:
        """Continue the partial file of an interrupted run from a checkpoint's counters (rows,
        frames, contacts): its data up to there is copied into a fresh file (a killed SWMR writer
        leaves the old one flagged as open), anything written after the checkpoint is dropped."""
        if not self.path.exists():
            raise RunFileError(f"{self.path}: partial run file to resume from is missing")
        rows, frames = int(counters["rows"]), int(counters["frames"])
        contacts = int(counters["contacts"])
        final, partial = self.final_path, self.path
        copy = partial.with_name(partial.name + ".resume")
        # the copy replaces the partial file only once it is complete: a failure here (a disk
        # still full) removes the unfinished copy and leaves the partial file as it was
        try:
            ensure_space(copy, partial.stat().st_size)
        except OutputWriteError as exc:
            raise OutputWriteError(copy, f"{exc.reason} to copy {partial.name} for the resume",
                                   exc.errno) from None
        old = h5py.File(partial, "r", libver="latest", swmr=True)
        try:
            meta = {k: v for k, v in old.attrs.items()
                    if k not in ("version", "units", "n_particles")}
            self.path = copy
            self.start(meta, old["particles/d"][()])
            f = self.file
            for group, count in (("series", rows), ("frames", frames), ("contacts", contacts)):
                for name, ds in old[group].items():
                    new = f[f"{group}/{name}"]
                    new.resize((count, *new.shape[1:]))
                    if count:
                        new[:count] = ds[:count]
            self.file.flush()
        except (OSError, RuntimeError) as exc:
            self._close_quietly()
            copy.unlink(missing_ok=True)
            self.path = partial
            raise self._failed(exc) from None
        finally:
            old.close()
        self.n_rows, self.n_frames, self.n_contacts = rows, frames, contacts
        os.replace(copy, partial)
        self.path, self.final_path = partial, final
        self.broken = False

    def counters(self) -> dict:
        return {"rows": self.n_rows + len(self.buffer), "frames": self.n_frames,
                "contacts": self.n_contacts}

    def series(self, row: dict) -> None:
        self.buffer.append(row)
        if time.monotonic() - self.last_flush > self.flush_every_s:
            self.flush()

    def frame(self, fr: dict) -> None:
        """Append a frame and flush (series rows included); a write error raises
        OutputWriteError with the file as it was after the previous flush."""
        if self.broken:
            raise OutputWriteError(self.path, "an earlier write failed")
        try:
            self._check_deferred()
            ensure_space(self.path, self._frame_bytes(fr["pairs"].shape[0]) + self._series_bytes())
            self._frame(fr)
            self._flush()
            self._check_deferred()
        except (OSError, RuntimeError) as exc:
            raise self._failed(exc) from None

    def _write_series(self) -> None:
        if not self.buffer:
            return
        f = self.file
        k = len(self.buffer)
        for col in self.columns:
            ds = f[f"series/{col}"]
            ds.resize((self.n_rows + k,))
            ds[self.n_rows:] = np.array([r[col] for r in self.buffer], dtype=ds.dtype)
        self.n_rows += k
        self.buffer.clear()

    def _frame(self, fr: dict) -> None:
        f = self.file
        idx = self.n_frames
        for name in _FRAME_SCALARS:
            ds = f[f"frames/{name}"]
            ds.resize((idx + 1,))
            ds[idx] = fr[name]
        ds = f["frames/reason"]
        ds.resize((idx + 1,))
        ds[idx] = str(fr.get("reason", ""))[:48].encode()
        for name in (*_FRAME_ARRAYS, "virial"):
            ds = f[f"frames/{name}"]
            ds.resize((idx + 1, *ds.shape[1:]))
            ds[idx] = fr[name]
        m = fr["pairs"].shape[0]
        start = self.n_contacts
        values = {"i": fr["pairs"][:, 0], "j": fr["pairs"][:, 1], "fn": fr["fn"], "ft": fr["ft"],
                  "branch": fr["branch"], "spring": fr["spring"], "sliding": fr["sliding"]}
        for name, arr in values.items():
            ds = f[f"contacts/{name}"]
            ds.resize((start + m, *ds.shape[1:]))
            if m:
                ds[start:] = arr
        for name, value in (("contact_start", start), ("contact_count", m)):
            ds = f[f"frames/{name}"]
            ds.resize((idx + 1,))
            ds[idx] = value
        self.n_contacts += m
        self.n_frames += 1

    def flush(self) -> None:
        if self.file is None or self.broken:
            return
        try:
            self._check_deferred()
            ensure_space(self.path, self._series_bytes())
            self._flush()
            self._check_deferred()
        except (OSError, RuntimeError) as exc:
            raise self._failed(exc) from None

    def _flush(self) -> None:
        self._write_series()
        self.file.flush()
        self.last_flush = time.monotonic()

    def _close_quietly(self) -> None:
        """Close a file whose last write failed: HDF5 tries to write its caches once more and
        reports that failure as well, which says nothing new."""
        f, self.file = self.file, None
        if f is None:
            return
        try:
            f.close()
        except (OSError, RuntimeError):
            pass

    def close(self, summary: dict | None = None, complete: bool = True) -> None:
        """Flush and close; when `complete`, add the summary and move the file to its name.
        After a failed write the file is closed without writing (it keeps what the last good
        flush wrote)."""
        try:
            self._close(summary, complete)
        finally:
            if self._previous_hook is not None and self.file is None:
                import gc

                gc.collect()  # frees h5py's objects of the file while the hook still listens
                (sys.unraisablehook, sys.excepthook), self._previous_hook = self._previous_hook, None

    def _close(self, summary: dict | None, complete: bool) -> None:
        if self.file is None:
            return
        if self.broken:
            self._close_quietly()
            if complete:
                raise OutputWriteError(self.path, "an earlier write failed")
            return
        try:
            self.flush()
        finally:
            if self.broken:
                self._close_quietly()
        if self.file is None:
            return
        try:
            self.file.close()
            self.file = None
            if not complete:
                return
            if summary:
                with h5py.File(self.path, "r+") as f:
                    for key, value in summary.items():
                        f.attrs[f"summary_{key}"] = value
            import gc

            gc.collect()  # a write HDF5 defers to the freeing of its buffers fails here
            self._check_deferred()
        except (OSError, RuntimeError) as exc:
            self._close_quietly()
            raise self._failed(exc) from None
        os.replace(self.path, self.final_path)


def _open(path: str | Path) -> h5py.File:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"run file not found: {path}")
    if not os.access(path, os.R_OK):
        raise RunFileError(f"{path}: permission denied (the file is not readable by this user)")
    try:
        # a plain open first: it fails fast on a truncated or corrupt file (an SWMR open
        # retries for a long time there)
        f = h5py.File(path, "r")
    except OSError as exc:
        if "already open for write" not in str(exc):
            raise RunFileError(f"{path}: not a readable HDF5 run file (truncated or corrupt?)"
                               ) from None
        try:  # a run being written, or left by a killed writer: read it as an SWMR reader
            f = h5py.File(path, "r", libver="latest", swmr=True)
        except OSError:
            raise RunFileError(f"{path}: not a readable HDF5 run file (truncated or corrupt?)"
                               ) from None
    if "series" not in f or "frames" not in f:
        f.close()
        raise RunFileError(f"{path}: not a packings run file (no /series or /frames)")
    return f


def read_meta(path: str | Path) -> dict:
    with _open(path) as f:
        meta = {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}
    for key in ("effects",):
        if isinstance(meta.get(key), str):
            meta[key] = json.loads(meta[key])
    return meta


def read_series(path: str | Path) -> pd.DataFrame:
    """The run's time series as a DataFrame (columns t, L, phi, p, ek, er, ep_n, ep_t, ea, c,
    p_slide, ... ; one row per output time)."""
    with _open(path) as f:
        g = f["series"]
        data = {name: g[name][()] for name in g}
    n = min((len(v) for v in data.values()), default=0)
    return pd.DataFrame({k: v[:n] for k, v in data.items()})


def n_frames(path: str | Path) -> int:
    with _open(path) as f:
        return _complete_frames(f)


def frame_index(path: str | Path) -> pd.DataFrame:
    """One row per complete frame, without the particle data: step, t, strain, L, L0, phi,
    stage, reason."""
    with _open(path) as f:
        count = _complete_frames(f)
        fr = f["frames"]
        out = pd.DataFrame({name: fr[name][:count] for name in _FRAME_SCALARS})
        out["reason"] = [r.decode() for r in fr["reason"][:count]]
    return out


def contact_counts(path: str | Path) -> np.ndarray:
    """The number of contacts of each complete frame (int64, one per frame)."""
    with _open(path) as f:
        return f["frames/contact_count"][:_complete_frames(f)]


def _complete_frames(f: h5py.File) -> int:
    # a frame counts once its last-written dataset holds it
    return int(min(f["frames/contact_count"].shape[0], f["frames/torque"].shape[0]))


def _frame(f: h5py.File, idx: int, count: int) -> dict:
    fr = f["frames"]
    out = {name: fr[name][idx].item() for name in _FRAME_SCALARS}
    out["reason"] = fr["reason"][idx].decode()
    for name in _FRAME_ARRAYS:
        out[name] = fr[name][idx]
    out["virial"] = fr["virial"][idx] if "virial" in fr else None
    out["d"] = f["particles/d"][()]
    start = int(fr["contact_start"][idx])
    m = int(fr["contact_count"][idx])
    c = f["contacts"]
    sl = slice(start, start + m)
    ft = c["ft"][sl]
    branch = c["branch"][sl]
    spring = c["spring"][sl]
    out["contacts"] = pd.DataFrame({
        "i": c["i"][sl], "j": c["j"][sl], "fn": c["fn"][sl],
        "ft": np.sqrt((ft**2).sum(axis=1)) if m else np.zeros(0),
        "ftx": ft[:, 0], "fty": ft[:, 1], "ftz": ft[:, 2],
        "bx": branch[:, 0], "by": branch[:, 1], "bz": branch[:, 2],
        "sx": spring[:, 0], "sy": spring[:, 1], "sz": spring[:, 2],
        "sliding": c["sliding"][sl],
    })
    out["index"] = idx
    out["n_frames"] = count
    out["effects"] = json.loads(f.attrs["effects"]) if "effects" in f.attrs else {}
    return out


def read_frame(path: str | Path, k: int = -1) -> dict:
    """Frame k (negative counts from the end): x (N, 3), d, v, omega, L, contacts (DataFrame
    with i, j, fn, ft (|f_t|), ftx, fty, ftz, bx, by, bz, sx, sy, sz, sliding), force, torque,
    t, strain, step, phi, stage."""
    with _open(path) as f:
        count = _complete_frames(f)
        if not -count <= k < count:
            raise IndexError(f"frame {k} out of range: {path} has {count} frame(s) "
                             f"(allowed {-count}..{count - 1})")
        return _frame(f, k % count, count)


def iter_contact_frames(path: str | Path):
    """The frames of a run in order, only what a force network needs: ``index``, ``step``,
    ``phi``, ``n_particles`` and ``contacts`` (i, j, fn, ft = |f_t|, as in `read_frame`), the
    file opened once.  A fifth of `iter_frames`' reading time (it reads every array)."""
    with _open(path) as f:
        count = _complete_frames(f)
        fr, c = f["frames"], f["contacts"]
        start, size = fr["contact_start"][:count], fr["contact_count"][:count]
        step, phi = fr["step"][:count], fr["phi"][:count]
        n_particles = int(f["particles/d"].shape[0])
        for k in range(count):
            sl = slice(int(start[k]), int(start[k] + size[k]))
            ft = c["ft"][sl]
            yield {"index": k, "step": step[k].item(), "phi": phi[k].item(),
                   "n_particles": n_particles,
                   "contacts": {"i": c["i"][sl], "j": c["j"][sl], "fn": c["fn"][sl],
                                "ft": np.sqrt((ft**2).sum(axis=1)) if size[k] else np.zeros(0)}}


def iter_frames(path: str | Path, frames=None):
    """The frames of a run in order (as `read_frame` returns them), the file opened once;
    `frames`: an iterable of indices (negative from the end), default all."""
    with _open(path) as f:
        count = _complete_frames(f)
        for k in range(count) if frames is None else frames:
            if not -count <= k < count:
                raise IndexError(f"frame {k} out of range: {path} has {count} frame(s) "
                                 f"(allowed {-count}..{count - 1})")
            yield _frame(f, k % count, count)


def create_diagrams_file(path: str | Path) -> h5py.File:
    """A new persistence-diagram file, one group per frame (filled by
    `packings.topology.write_diagrams`); close it when done."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return h5py.File(path, "w")


# ---- checkpoints ------------------------------------------------------------------------------
_STATE_ARRAYS = ("x", "v", "omega", "force", "torque", "virial", "pairs", "spring", "sliding")
_STATE_SCALARS = ("t", "strain", "L", "L0", "step")


def write_checkpoint(path: str | Path, frame: dict, d: np.ndarray, position: dict,
                     counters: dict, digest: str) -> None:
    """Full engine state + protocol position + output counters, written atomically; the
    previous checkpoint is kept as <path>.prev (never more than two on disk)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        ensure_space(tmp, sum(np.asarray(frame[name]).nbytes for name in _STATE_ARRAYS)
                     + d.nbytes + 16384)
        with h5py.File(tmp, "w") as f:
            for name in _STATE_ARRAYS:
                f.create_dataset(name, data=frame[name])
            f.create_dataset("d", data=d)
            for name in _STATE_SCALARS:
                f.attrs[name] = frame[name]
            for key, value in position.items():
                f.attrs[f"position_{key}"] = value
            for key, value in counters.items():
                f.attrs[f"counter_{key}"] = value
            f.attrs["digest"] = digest
    except (OSError, RuntimeError) as exc:
        tmp.unlink(missing_ok=True)  # the previous checkpoint stays the valid one
        if isinstance(exc, OutputWriteError):
            raise
        reason, code = _reason(exc)
        raise OutputWriteError(tmp, reason, code) from None
    if path.exists():  # keep the previous one, and never leave a moment without a checkpoint
        prev = path.with_name(path.name + ".prev")
        prev.unlink(missing_ok=True)
        os.link(path, prev)
    os.replace(tmp, path)


def read_checkpoint(path: str | Path):
    """(state, position, counters, digest) of a checkpoint file; `state` is a dict of plain
    arrays and scalars (x, v, omega, force, torque, virial, pairs, spring, sliding, d; t, strain,
    L, L0, step), from which the engine builds its State."""
    with h5py.File(path, "r") as f:
        state = {name: f[name][()] for name in _STATE_ARRAYS}
        attrs = dict(f.attrs)
        state["d"] = f["d"][()]
    state["sliding"] = state["sliding"].astype(bool)
    for name in _STATE_SCALARS:
        state[name] = int(attrs[name]) if name == "step" else float(attrs[name])
    position = {k[len("position_"):]: int(v) for k, v in attrs.items()
                if k.startswith("position_")}
    counters = {k[len("counter_"):]: int(v) for k, v in attrs.items()
                if k.startswith("counter_")}
    return state, position, counters, str(attrs["digest"])
