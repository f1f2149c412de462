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


def realisation(config: dict, seed: int | str) -> dict:
    """The preset of one realisation: `seed` set, `seeds` dropped (a realisation's rules do not
    depend on which other seeds run)."""
    out = {k: v for k, v in config.items() if k != "seeds"}
    out["seed"] = int(seed)
    return out


def mu_labels(config: dict) -> list[str]:
    return [label(m) for m in config["mu"]]


def zoom_runs(config: dict) -> list[tuple[str, str]]:
    """(mu, rate) labels of every zoom run: all mu at the zoom rate, mu = 0.1 also at the
    extra rates (Fig. 6)."""
    base = label(config["zoom"]["strain_rate"])
    runs = [(m, base) for m in mu_labels(config)]
    if any(math.isclose(float(m), 0.1) for m in config["mu"]):
        for r in config["zoom"]["extra_rates"]:
            if label(r) != base:
                runs.append((label(0.1), label(r)))
    return runs


def realisation_dir(results: str | Path, seed: int | str) -> str:
    """The folder of one realisation's runs, topology, tables, logs: results/<preset>/seed<S>."""
    return f"{results}/seed{int(seed)}"
