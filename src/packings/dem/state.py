"""Engine state and where its outputs go: `State` (everything needed to continue a run bit for
bit), the `Sink` protocol (series rows and frames; `packings.io.HDF5Sink` writes files) and
`MemorySink`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


class Interrupted(Exception):
    """The run stopped at a checkpoint on request (SIGTERM/SIGINT); rerun to continue."""


class NumericalError(RuntimeError):
    """The state became non-finite or unphysical; the message names particle, step, quantity."""


@dataclass
class State:
    """Everything needed to continue a run bit for bit."""

    x: np.ndarray
    v: np.ndarray
    d: np.ndarray
    box: float
    box0: float
    w: np.ndarray | None = None
    strain: float = 0.0
    t: float = 0.0
    step: int = 0
    force: np.ndarray | None = None
    torque: np.ndarray | None = None
    virial: np.ndarray | None = None  # (N,) per-particle contact virial sum f_n r
    pairs: np.ndarray | None = None  # (M, 2) contacts carrying a tangential spring
    springs: np.ndarray | None = None  # (M, 3)
    sliding: np.ndarray | None = None  # (M,)
    # (M, 3) pair force of each contact in `pairs`: only what a frame written before the first
    # step reports (the step recomputes it)
    pair_force: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def configuration(self, copy: bool = True) -> State:
        """Positions, velocities, diameters, box and clock only: the start of a run with another
        model, whose forces and springs are computed afresh (arrays copied unless `copy` is
        False)."""
        c = (lambda a: a.copy()) if copy else (lambda a: a)
        return State(x=c(self.x), v=c(self.v), d=c(self.d), box=self.box, box0=self.box0,
                     strain=self.strain, t=self.t, step=self.step)

    def phi(self) -> float:
        return float(np.sum(np.pi * self.d**3 / 6.0) / self.box**3)


class Sink(Protocol):
    def start(self, meta: dict, d: np.ndarray) -> None: ...
    def series(self, row: dict) -> None: ...
    def frame(self, frame: dict) -> None: ...
    def close(self) -> None: ...


@dataclass
class MemorySink:
    """Keeps outputs in memory (tests, small runs)."""

    meta: dict = field(default_factory=dict)
    rows: list = field(default_factory=list)
    frames: list = field(default_factory=list)

    def start(self, meta, d):
        self.meta = dict(meta)
        self.d = d.copy()

    def series(self, row):
        self.rows.append(dict(row))

    def frame(self, frame):
        self.frames.append({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in frame.items()})

    def close(self):
        pass


def state_from_checkpoint(c: dict) -> State:
    """The State of a checkpoint's plain arrays (`packings.io.read_checkpoint`)."""
    return State(x=c["x"], v=c["v"], d=c["d"], box=float(c["L"]), box0=float(c["L0"]),
                 w=c["omega"], strain=float(c["strain"]), t=float(c["t"]), step=int(c["step"]),
                 force=c["force"], torque=c["torque"], virial=c["virial"], pairs=c["pairs"],
                 springs=c["spring"], sliding=np.asarray(c["sliding"], dtype=bool))


def state_from_frame(fr: dict) -> State:
    """A restartable State from a frame as `packings.io.read_frame` returns it."""
    con = fr["contacts"]
    return State(
        x=np.ascontiguousarray(fr["x"]), v=np.ascontiguousarray(fr["v"]), d=fr["d"],
        box=fr["L"], box0=fr["L0"], w=np.ascontiguousarray(fr["omega"]), strain=fr["strain"],
        t=fr["t"], step=int(fr["step"]), force=np.ascontiguousarray(fr["force"]),
        torque=np.ascontiguousarray(fr["torque"]),
        virial=None if fr["virial"] is None else np.ascontiguousarray(fr["virial"]),
        pairs=con[["i", "j"]].to_numpy(dtype=np.int64),
        springs=con[["sx", "sy", "sz"]].to_numpy(dtype=np.float64),
        sliding=con["sliding"].to_numpy(dtype=bool),
        pair_force=_pair_forces(con),
    )


def _pair_forces(con) -> np.ndarray | None:
    """f_n n + f_t of each stored contact, n the unit branch vector (the decomposition that
    `observables.contact_table` undoes)."""
    if not {"bx", "ftx"} <= set(con.columns):
        return None
    b = con[["bx", "by", "bz"]].to_numpy(dtype=np.float64)
    r = np.linalg.norm(b, axis=1)
    n = np.divide(b, r[:, None], out=np.tile([1.0, 0.0, 0.0], (len(b), 1)),
                  where=r[:, None] > 0)
    ft = con[["ftx", "fty", "ftz"]].to_numpy(dtype=np.float64)
    return np.ascontiguousarray(con["fn"].to_numpy(dtype=np.float64)[:, None] * n + ft)
