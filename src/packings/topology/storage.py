"""Storage helpers (the only I/O in this package): HDF5 groups and tidy tables."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .analysis import DIMS, FrameTopology, frame_distances

__all__ = ["write_diagrams", "read_diagrams", "measures_table", "distances_table"]

_CONVENTION = (
    "rows (birth, death), birth > death, force filtration from above; "
    "never-dying classes have death = 0; zero-length pairs dropped"
)


def write_diagrams(group, topo: FrameTopology, **attrs) -> None:
    """Write a frame's diagrams into an h5py group: ``<network>/beta<d>`` float64
    datasets (shape (k, 2)) with attributes; skipped networks get a subgroup whose
    ``skipped`` attribute holds the reason.  Extra ``attrs`` go on ``group``."""
    for k, v in attrs.items():
        group.attrs[k] = v
    group.attrs["mu"] = topo.mu
    group.attrs["flag_complex"] = topo.flag
    if topo.n_particles is not None:
        group.attrs["n_particles"] = int(topo.n_particles)
    for name, net in topo.networks.items():
        g = group.require_group(name)
        if not net.exists:
            g.attrs["skipped"] = net.skipped
            continue
        for d in DIMS:
            arr = topo.diagrams[name][d]
            ds = g.create_dataset(f"beta{d}", data=np.asarray(arr, dtype=np.float64))
            ds.attrs["dim"] = d
            ds.attrs["columns"] = "birth,death"
            ds.attrs["convention"] = _CONVENTION


def read_diagrams(group) -> tuple[dict[str, dict[int, np.ndarray]], dict[str, str]]:
    """Inverse of :func:`write_diagrams`: ``(diagrams, skipped)``."""
    dg, skipped = {}, {}
    for name in group:
        g = group[name]
        if "skipped" in g.attrs:
            skipped[name] = str(g.attrs["skipped"])
            continue
        dg[name] = {d: np.asarray(g[f"beta{d}"][()], dtype=np.float64) for d in DIMS}
    return dg, skipped


def measures_table(frames, **metadata) -> pd.DataFrame:
    """Tidy table of measures.  ``frames``: mapping or iterable of (frame, FrameTopology).
    One row per frame x existing network x dim, TP also of the forces themselves
    (``total_persistence_force`` = TP x ``force_scale``, the force a normalised weight of 1
    stands for: <f_n> for the normal network, mu <f_n> for the tangential one).
    ``metadata`` (e.g. mu, rate, p, phi) become constant columns, or per-frame columns when
    given as a mapping frame->value."""
    items = frames.items() if hasattr(frames, "items") else frames
    rows = []
    for frame, topo in items:
        nets = topo.networks
        for name, per_dim in topo.measures.items():
            scale = nets[name].scale
            for d, m in per_dim.items():
                rows.append({"frame": frame, "network": name, "dim": d, **m.as_dict(),
                             "force_scale": scale,
                             "total_persistence_force": m.total_persistence * scale})
    cols = ["frame", "network", "dim", "n_generators", "total_persistence", "mean_lifespan",
            "n_generators_per_particle", "total_persistence_per_particle", "force_scale",
            "total_persistence_force"]
    df = pd.DataFrame(rows, columns=cols)
    return _add_meta(df, metadata, "frame")


# the workflow's `topology.distance` names -> `wasserstein(method=...)`
W2_METHODS = {"exact": "auto", "pot": "pot"}


def distances_table(frames, distance: str = "exact", timings: dict | None = None,
                    **metadata) -> pd.DataFrame:
    """W2 and bottleneck between consecutive frames (in the given order): columns
    frame_a, frame_b, network, dim, w2, bottleneck (+ metadata).  Pairs where a network
    is skipped in either frame are left out. `distance`: 'exact' (the certified sparse solver,
    POT for what it cannot certify) or 'pot' (POT's dense solver throughout). `timings`: as
    in `frame_distances`, summed over the pairs."""
    if distance not in W2_METHODS:
        raise ValueError(f"topology.distance = {distance!r}: expected one of "
                         f"{', '.join(W2_METHODS)}")
    items = list(frames.items() if hasattr(frames, "items") else frames)
    rows = []
    for (fa, ta), (fb, tb) in zip(items[:-1], items[1:], strict=True):
        for rec in frame_distances(ta, tb, timings, method=W2_METHODS[distance]):
            if rec.get("skipped"):
                continue
            rows.append({"frame_a": fa, "frame_b": fb, **rec})
    cols = ["frame_a", "frame_b", "network", "dim", "w2", "bottleneck"]
    df = pd.DataFrame(rows, columns=cols)
    return _add_meta(df, metadata, "frame_b")


def _add_meta(df, metadata, key):
    for k, v in metadata.items():
        df[k] = df[key].map(v) if hasattr(v, "get") else v
    return df
