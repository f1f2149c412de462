"""Which runs a preset makes and how they are named: realisations (seeds), mu and rate labels,
the zoom runs, a realisation's folder. Plain functions of the preset, below every package that
names runs (the workflow builds scenes from them, the analysis finds its tables by them)."""

from __future__ import annotations

import math
from pathlib import Path


def label(value: float) -> str:
    """Canonical wildcard text of a number: 0, 0.0001, 0.1, 1, 1e-06 ..."""
    return f"{float(value):g}"


def seeds(config: dict) -> list[int]:
    """The realisations of a preset: `seeds` (on the command line it overrides a preset's
    `seed`), else the one `seed`."""
    listed = config.get("seeds")
    if listed:
        return [int(s) for s in listed]
    return [int(config["seed"])]


WINDOWS = "windows"  # an extra realisation that feeds only the zoom windows at the zoom rate


def realisation(config: dict, seed: int | str) -> dict:
    """The preset of one realisation: `seed` set, `seeds` and `extra_seeds` dropped (a
    realisation's rules do not depend on which other seeds run). With `extra_seeds: windows`
    every seed but the first gets `scope: windows`: its loading stops at p_z and it is
    zoomed at the zoom rate only (:func:`zoom_runs`); the first realisation runs everything."""
    out = {k: v for k, v in config.items() if k not in ("seeds", "extra_seeds")}
    out["seed"] = int(seed)
    if config.get("extra_seeds") == WINDOWS and int(seed) != seeds(config)[0]:
        out["scope"] = WINDOWS
    return out


def windows_only(config: dict) -> bool:
    """Whether a realisation's preset (:func:`realisation`) feeds only the zoom windows."""
    return config.get("scope") == WINDOWS


def mu_labels(config: dict) -> list[str]:
    return [label(m) for m in config["mu"]]


def zoom_runs(config: dict) -> list[tuple[str, str]]:
    """(mu, rate) labels of every zoom run: all mu at the zoom rate, mu = 0.1 also at the
    extra rates (Fig. 6) unless the realisation feeds only the windows."""
    base = label(config["zoom"]["strain_rate"])
    runs = [(m, base) for m in mu_labels(config)]
    if any(math.isclose(float(m), 0.1) for m in config["mu"]) and not windows_only(config):
        for r in config["zoom"]["extra_rates"]:
            if label(r) != base:
                runs.append((label(0.1), label(r)))
    return runs


def seed_zoom_runs(config: dict) -> dict[int, list[tuple[str, str]]]:
    """Every realisation's zoom runs (:func:`zoom_runs` of its :func:`realisation`)."""
    return {s: zoom_runs(realisation(config, s)) for s in seeds(config)}


def realisation_dir(results: str | Path, seed: int | str) -> str:
    """The folder of one realisation's runs, topology, tables, logs: results/<preset>/seed<S>."""
    return f"{results}/seed{int(seed)}"
