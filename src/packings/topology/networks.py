"""Normal and tangential force networks of one frame (physics-free, no I/O)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Network", "force_networks"]


@dataclass(frozen=True)
class Network:
    """Edge list of a force network; ``skipped`` holds the reason when it does not exist
    (then the arrays are empty)."""

    name: str
    i: np.ndarray
    j: np.ndarray
    w: np.ndarray
    skipped: str | None = None
    # the force a weight of 1 stands for (<f_n>, or mu <f_n>): weight x scale is the force
    scale: float = float("nan")

    @property
    def exists(self) -> bool:
        return self.skipped is None


def _empty(name, reason):
    e = np.zeros(0, dtype=np.int64)
    return Network(name, e, e.copy(), np.zeros(0), reason)


def force_networks(contacts, mu: float) -> dict[str, Network]:
    """Build ``{'normal': Network, 'tangential': Network}`` from a contacts table.

    ``contacts`` needs columns ``i, j, fn, ft`` (``ft`` = tangential force magnitude).
    Weights: ``fn* = fn / <fn>`` and ``ft* = |ft| / (mu <fn>)``, ``<fn>`` the mean normal
    force over the contacts of the frame.  Only contacts (rows) enter, so particles
    without contacts (rattlers) are not nodes.  A contact whose normal force is not
    compressive (f_n <= 0: the dashpot pulls harder than the spring pushes while it opens)
    transmits no force and is not an edge.  The tangential network is skipped, with
    the reason, when ``mu == 0``; both are skipped when there are no contacts or
    ``<fn> == 0``."""
    for col in ("i", "j", "fn", "ft"):
        if col not in contacts:
            raise KeyError(f"contacts table lacks column {col!r}")
    i = np.asarray(contacts["i"], dtype=np.int64)
    j = np.asarray(contacts["j"], dtype=np.int64)
    fn = np.asarray(contacts["fn"], dtype=np.float64)
    ft = np.abs(np.asarray(contacts["ft"], dtype=np.float64))
    loaded = fn > 0.0
    if not loaded.all():
        i, j, fn, ft = i[loaded], j[loaded], fn[loaded], ft[loaded]
    if fn.size == 0:
        r = "no contacts in frame"
        return {"normal": _empty("normal", r), "tangential": _empty("tangential", r)}
    mean_fn = float(fn.mean())
    if not np.isfinite(mean_fn) or mean_fn <= 0.0:
        r = f"mean normal force is {mean_fn!r} (cannot normalise)"
        return {"normal": _empty("normal", r), "tangential": _empty("tangential", r)}
    normal = Network("normal", i, j, fn / mean_fn, scale=mean_fn)
    if mu == 0:
        tang = _empty("tangential", "mu == 0: frictionless, no tangential force network")
    elif not (np.isfinite(mu) and mu > 0):
        raise ValueError(f"mu must be >= 0, got {mu!r}")
    else:
        tang = Network("tangential", i, j, ft / (mu * mean_fn), scale=mu * mean_fn)
    return {"normal": normal, "tangential": tang}
