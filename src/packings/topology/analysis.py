"""Frame-level analysis object (freud/GUDHI style: construct, ``compute()``, read)."""

from __future__ import annotations

import time

import numpy as np

from .diagrams import diagrams as _diagrams
from .distances import bottleneck, wasserstein
from .measures import Measures, measures
from .networks import Network, force_networks

__all__ = ["FrameTopology", "frame_distances"]

NETWORKS = ("normal", "tangential")
DIMS = (0, 1)


def _readonly(a):
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


class FrameTopology:
    """Persistence analysis of one frame.

    >>> ft = FrameTopology(contacts, mu=0.1, n_particles=4096).compute()
    >>> ft.diagrams["normal"][1]      # beta1 diagram of the normal network
    >>> ft.measures["tangential"][0]  # Measures of beta0, tangential network
    >>> ft.skipped                    # {'tangential': reason} when it does not exist
    """

    def __init__(self, contacts, mu: float, n_particles: int | None = None, *, flag=True):
        self._contacts = contacts
        self.mu = float(mu)
        self.n_particles = n_particles
        self.flag = bool(flag)
        self._done = False

    def compute(self) -> FrameTopology:
        nets = force_networks(self._contacts, self.mu)
        self._networks: dict[str, Network] = nets
        self._diagrams: dict[str, dict[int, np.ndarray]] = {}
        self._measures: dict[str, dict[int, Measures]] = {}
        for name, net in nets.items():
            if not net.exists:
                continue
            dg = _diagrams(net.i, net.j, net.w, flag=self.flag)
            self._diagrams[name] = {d: _readonly(dg[d]) for d in DIMS}
            self._measures[name] = {d: measures(dg[d], self.n_particles) for d in DIMS}
        self._done = True
        return self

    def _check(self):
        if not self._done:
            raise RuntimeError("call compute() first")

    @property
    def networks(self) -> dict[str, Network]:
        self._check()
        return dict(self._networks)

    @property
    def diagrams(self) -> dict[str, dict[int, np.ndarray]]:
        """Read-only (birth, death) arrays per existing network and dimension."""
        self._check()
        return {k: dict(v) for k, v in self._diagrams.items()}

    @property
    def measures(self) -> dict[str, dict[int, Measures]]:
        self._check()
        return {k: dict(v) for k, v in self._measures.items()}

    @property
    def skipped(self) -> dict[str, str]:
        """Networks that do not exist in this frame, with the reason."""
        self._check()
        return {k: n.skipped for k, n in self._networks.items() if not n.exists}


def frame_distances(a: FrameTopology, b: FrameTopology, timings: dict | None = None,
                    **w2_kwargs) -> list[dict]:
    """W2 and bottleneck between two frames, per network present in both and per dim.
    Returns records ``{network, dim, w2, bottleneck}``; networks skipped in either frame
    are reported with ``skipped`` set (no distance computed). `timings`, if given, gets
    the seconds spent in each distance added to its ``w2`` and ``bottleneck`` entries."""
    clock = {} if timings is None else timings
    out = []
    da, db = a.diagrams, b.diagrams
    for name in NETWORKS:
        if name not in da or name not in db:
            reason = a.skipped.get(name) or b.skipped.get(name)
            out.append({"network": name, "dim": None, "skipped": reason})
            continue
        for d in DIMS:
            t0 = time.perf_counter()
            w2 = wasserstein(da[name][d], db[name][d], **w2_kwargs)
            t1 = time.perf_counter()
            bn = bottleneck(da[name][d], db[name][d])
            t2 = time.perf_counter()
            clock["w2"] = clock.get("w2", 0.0) + (t1 - t0)
            clock["bottleneck"] = clock.get("bottleneck", 0.0) + (t2 - t1)
            out.append({"network": name, "dim": d, "w2": w2, "bottleneck": bn})
    return out
