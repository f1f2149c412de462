"""Scenes and labels of the reproduction workflow, built from a validated preset.

The Snakemake rules stay thin: they call these functions to turn a preset into DEM scenes.
"""

from __future__ import annotations

import math
from pathlib import Path

from packings.layout import (
    label,
    mu_labels,
    realisation,
    realisation_dir,
    seed_zoom_runs,
    seeds,
    windows_only,
    zoom_runs,
)


def _physics(config: dict, mu: float) -> dict:
    return {
        "material": dict(config["material"]),
        "contact": {**config["contact"], "mu": float(mu)},
        "background": dict(config["background"]),
        "time_step": dict(config["time_step"]),
        "threads": int(config["threads"]),
    }


def initial_scene(config: dict) -> dict:
    """One random frictionless packing at phi0: every mu starts from it (paper Sec. 3.1),
    prepared as the preset's `preparation` block says (placement, kinetic state)."""
    part = config["particles"]
    prep = config["preparation"]
    initial = {"phi": float(prep["phi0"]), "phi_start": float(prep["phi_start"]),
               "strain_rate": float(prep["strain_rate"]),
               "placement": str(prep.get("placement", "compress")),
               "kinetic": str(prep.get("kinetic", "as_compressed"))}
    if initial["placement"] == "random":
        initial["overlap_tolerance"] = float(prep.get("overlap_tolerance", 1e-6))
    if initial["kinetic"] == "relaxed":
        (kind, value), = dict(prep.get("relax_until", {"ek": 1e-10})).items()
        initial["relax_until"] = {str(kind): float(value)}
        if kind != "duration":
            initial["relax_max_duration"] = float(prep.get("relax_max_duration", 1e4))
    return {
        "particles": {"count": int(part["count"]), "diameter_min": float(part["diameter_min"]),
                      "diameter_max": float(part["diameter_max"]), "seed": int(config["seed"])},
        "initial": initial,
        **_physics(config, 0.0),
        "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}],
        "output": {"series_every": {"steps": 1}, "frames_every": {"steps": 1},
                   "checkpoint_every_s": float(config["checkpoint_every_s"])},
    }


def loading_scene(config: dict, mu: float, initial_run: str | Path) -> dict:
    """Compression from phi0 through p_z (an exact frame there) up to phi_max (to p_z only in a
    realisation that feeds only the zoom windows), from the
    prepared packing exactly as prepared (frame 0 of the initial run: a quenched start is at
    rest to the last bit)."""
    load = config["loading"]
    protocol = [
        {"strain_rate": float(load["strain_rate"]), "until": {"pressure": float(load["p_z"])}},
        {"strain_rate": float(load["strain_rate"]), "until": {"phi": float(load["phi_max"])}},
    ]
    if windows_only(config):  # a realisation that feeds only the zoom windows stops at p_z
        protocol = protocol[:1]
    return {
        "initial": {"restart": str(initial_run), "frame": 0},
        **_physics(config, mu),
        "protocol": protocol,
        "output": {"series_every": {"strain": float(load["series_every_strain"])},
                   "frames_every": {"strain": float(load["frames_every_strain"])},
                   "checkpoint_every_s": float(config["checkpoint_every_s"])},
    }


def pz_frame(load_run: str | Path) -> int:
    """Index of the frame at the first crossing of p_z (end of the loading's first stage)."""
    from packings.io import frame_index

    frames = frame_index(load_run)
    hits = frames.index[(frames["stage"] == 0)
                        & frames["reason"].str.startswith("end of stage")].tolist()
    if not hits:
        raise ValueError(f"{load_run}: no frame at the end of the p_z stage")
    return int(hits[0])


def run_in_start(config: dict, load_run: str | Path) -> tuple[int, float]:
    """(loading frame, strain still at the loading rate) where the run-in of a zoom starts:
    the last loading frame at least `zoom.run_in_strain` before the p_z frame, and the strain
    from it to exactly that distance before p_z."""
    from packings.io import frame_index

    run_in = float(config["zoom"].get("run_in_strain", 0.0))
    frames = frame_index(load_run)
    k_pz = pz_frame(load_run)
    start = float(frames["strain"].iloc[k_pz]) - run_in
    before = frames.index[(frames.index <= k_pz) & (frames["strain"] <= start)].tolist()
    if not before:
        first = float(frames["strain"].iloc[0])
        raise ValueError(
            f"zoom.run_in_strain = {run_in:g} reaches before the first frame of {load_run} "
            f"(p_z is at strain {float(frames['strain'].iloc[k_pz]) - first:.4g} from it): "
            "allowed 0 <= run_in_strain < that")
    k = int(before[-1])
    return k, max(start - float(frames["strain"].iloc[k]), 0.0)


def zoom_scene(config: dict, mu: float, rate: float, load_run: str | Path,
               restart_as: str | Path | None = None) -> dict:
    """Slow compression to p_z + dp with frames on one strain grid for every mu and rate; the
    run ends on the first frame of the grid past p_z + dp, so its last interval is a full one.

    The window starts at the exact p_z state of a compression at the zoom rate: a run-in
    (`zoom.run_in_strain` of strain at the zoom rate up to p_z, recorded only at its end) from
    the loading branch, so that the hand-over from the loading rate is not in the window. With
    run_in_strain = 0 the window starts at the loading's own p_z frame.

    `restart_as`: how the scene names `load_run` (e.g. relative to the scene file)."""
    restart_as = load_run if restart_as is None else restart_as
    zoom = config["zoom"]
    p_z = float(config["loading"]["p_z"])
    frame_strain = float(zoom["frames_every_strain"])
    window = {"strain_rate": float(rate), "until": {"pressure": p_z + float(zoom["dp"])},
              "end_on_frame": True}
    if float(zoom.get("run_in_strain", 0.0)) > 0.0:
        frame, at_loading_rate = run_in_start(config, load_run)
        run_in = [{"strain_rate": float(rate), "until": {"pressure": p_z}, "record": False}]
        if at_loading_rate > 0.0:
            run_in.insert(0, {"strain_rate": float(config["loading"]["strain_rate"]),
                              "until": {"strain": at_loading_rate}, "record": False})
        protocol = [*run_in, window]
    else:
        frame, protocol = pz_frame(load_run), [window]
    return {
        "initial": {"restart": str(restart_as), "frame": frame},
        **_physics(config, mu),
        "protocol": protocol,
        "output": {"series_every": {"strain": frame_strain / int(zoom["series_per_frame"])},
                   "frames_every": {"strain": frame_strain},
                   "checkpoint_every_s": float(config["checkpoint_every_s"])},
    }


def rate_order(rates: list[str]) -> list[str]:
    return sorted(rates, key=lambda r: -float(r))


__all__ = ["label", "seeds", "realisation", "realisation_dir", "mu_labels", "initial_scene",
           "loading_scene", "zoom_scene", "zoom_runs", "seed_zoom_runs", "windows_only",
           "pz_frame", "run_in_start", "rate_order"]


def sim_mem_mb(n_particles: int) -> int:
    """Memory request of a DEM rule: ~2 kB per particle (state, pair arrays, HDF5 buffers)."""
    return int(max(1000, 2 * n_particles))


def figure_inputs(config: dict, results: str) -> dict[str, dict[str, list[str]]]:
    """Input files of every figure rule, keyed by artefact name then by input kind: exactly the
    keys the figure registry (`packings.figures.FIGURES`) says each figure reads, for the mu and
    rates it names; the per-run tables of every realisation (seed-major), the ensemble's window
    averages."""
    from packings.figures import FIGURES, inputs_of

    mus = mu_labels(config)
    zoom_rate = label(config["zoom"]["strain_rate"])
    per_seed = seed_zoom_runs(config)
    dirs = [realisation_dir(results, s) for s in seeds(config)]
    runs_of = dict(zip(dirs, per_seed.values(), strict=True))

    def pick(values):
        if values is None:
            return list(mus)
        return [m for m in mus if any(math.isclose(float(m), float(x)) for x in values)]

    def files(key, picked, every_rate):
        kind, _, what = key.partition("_")
        if key == "window":
            return [f"{results}/analysis/window_averages.csv"]
        if key == "event_particles":  # the first realisation's event view
            return [f"{dirs[0]}/analysis/event_particles.csv"] if picked else []
        if kind == "load":
            return [f"{d}/analysis/load_mu{m}_{what}.csv" for d in dirs for m in picked]
        return [f"{d}/analysis/zoom_mu{m}_rate{r}_{what}.csv" for d in dirs for m, r in runs_of[d]
                if m in picked and (every_rate or r == zoom_rate)]

    figures = {}
    for name, spec in FIGURES.items():
        if name == "table1":  # its own rule, on the analysis' table
            continue
        picked = pick(spec["mu"])
        figures[name] = {key: files(key, picked, spec["rates"] == "every")
                         for key in inputs_of(name)}
    return dict(sorted(figures.items()))


_RULE_KEYS = {
    "initial": ("seed", "threads", "particles", "material", "contact", "background", "time_step",
                "preparation", "checkpoint_every_s"),
    "load": ("seed", "threads", "particles", "material", "contact", "background", "time_step",
             "preparation", "checkpoint_every_s", "loading", "scope"),
    "zoom": ("seed", "threads", "particles", "material", "contact", "background", "time_step",
             "preparation", "checkpoint_every_s", "loading", "zoom", "scope"),
    "topology": ("topology",),
    "figure": ("preset", "mu", "loading", "zoom"),
    "accuracy": ("accuracy", "loading", "time_step", "particles", "topology", "preset", "mu",
                 "zoom", "material", "contact", "threads", "preparation"),
}


def rule_config(config: dict, kind: str, seed: int | str | None = None) -> dict:
    """The part of the preset a rule depends on: passed as its `params`, so that changing an
    unrelated key (a figure setting, the accuracy study, another seed) never reruns a
    simulation. `seed`: the realisation of a per-seed rule."""
    if seed is not None:
        config = realisation(config, seed)
    return {k: config[k] for k in _RULE_KEYS[kind] if k in config}
