"""The claims table's notes on cost: what the paper had that a run lacks, and what the cost
model (`packings estimate`) predicts for it. Workflow side: the analysis package reads these
sentences (`RunData.notes`) and never the cost model itself."""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from pathlib import Path

from packings.analysis import claims as C
from packings.workflow import cost
from packings.workflow.cost import human_duration


def _predicted(config: Mapping, rule: str, **over) -> float:
    v = copy.deepcopy(dict(config))
    for key, value in over.items():
        if isinstance(value, dict):
            v[key] = {**v.get(key, {}), **value}
        else:
            v[key] = value
    return float(sum(c.seconds for c in cost.rule_costs(v) if c.rule == rule))


def cost_notes(config: Mapping, paper: Mapping | None = None) -> dict[str, str]:
    """Sentences naming what the paper had that this run lacks and the cost model's time for
    it with this run's N (keys: zoom_rate, slow_rates, loading_rate, size, frames)."""
    try:
        n = int(config["particles"]["count"])
        mus = [float(m) for m in config["mu"]]
        zr, lr = float(config["zoom"]["strain_rate"]), float(config["loading"]["strain_rate"])
        rates01 = [zr, *map(float, config["zoom"].get("extra_rates", []))]
        fe = float(config["loading"]["frames_every_strain"])
        notes = {}
        if zr <= C.PAPER_ZOOM_RATE:
            notes["zoom_rate"] = "This run compresses the window at the paper's rate."
        else:
            t = _predicted(config, "zoom", zoom={"strain_rate": C.PAPER_ZOOM_RATE,
                                                 "extra_rates": []})
            notes["zoom_rate"] = (f"The paper compresses the window at {C.PAPER_ZOOM_RATE:g}, "
                                  f"this run at {zr:g} ({zr / C.PAPER_ZOOM_RATE:g}x faster); the "
                                  f"{len(mus)} zoom runs at {C.PAPER_ZOOM_RATE:g} with N = {n} "
                                  f"are predicted at {human_duration(t)} (packings estimate).")
        slow = [_predicted(config, "zoom", mu=[0.1], zoom={"strain_rate": r, "extra_rates": []})
                for r in C.PAPER_SLOW_RATES]
        notes["slow_rates"] = (f"The paper's Fig. 6 reaches {min(C.PAPER_SLOW_RATES):g}, this "
                               f"run's slowest mu = 0.1 rate is {min(rates01):g}; mu = 0.1 at "
                               + " and ".join(f"{r:g}" for r in C.PAPER_SLOW_RATES)
                               + f" with N = {n} is predicted at "
                               + " and ".join(human_duration(t) for t in slow) + ".")
        if lr <= C.PAPER_LOADING_RATE:
            notes["loading_rate"] = "This run loads at the paper's rate."
        else:
            t = _predicted(config, "load", loading={"strain_rate": C.PAPER_LOADING_RATE})
            notes["loading_rate"] = (f"The paper loads at {C.PAPER_LOADING_RATE:g}, this run at "
                                     f"{lr:g}; the {len(mus)} loading branches at "
                                     f"{C.PAPER_LOADING_RATE:g} with N = {n} are predicted at "
                                     f"{human_duration(t)}.")
        size = f"The paper has N = {C.PAPER_N}, this run N = {n}"
        if paper is not None and n < C.PAPER_N:
            total = sum(c.seconds for c in cost.rule_costs(paper))
            size += (f"; the paper preset (workflow/presets/paper.yaml) is predicted at "
                     f"{human_duration(total)} in all")
        notes["size"] = size + "." if n < C.PAPER_N else "This run has the paper's N."
        notes["frames"] = (f"Loading frames are {fe:g} apart in strain (about {2.1 * fe:.2g} in "
                           "phi); a value at fixed phi needs 4 frames within +-0.01.")
    except (KeyError, TypeError, ValueError, ImportError):
        return {}
    return notes


def paper_preset(path: str | Path) -> dict | None:
    """The validated paper preset (as `packings estimate --configfile` reads it), or None."""
    try:
        from packings.workflow.preset import load_preset

        return load_preset(path)
    except (OSError, ValueError, KeyError, ImportError) as err:
        del err
        return None


# DEM and topology rules an artefact's inputs come from (figures registry keys)
_RULES_OF_INPUT = {"table1": {"initial", "load"}, "load_series": {"initial", "load"},
                   "load_measures": {"initial", "load", "topology_load"},
                   "zoom_series": {"initial", "load", "zoom"},
                   "zoom_events": {"initial", "load", "zoom"},
                   "zoom_frames": {"initial", "load", "zoom"},
                   "event_particles": {"initial", "load", "zoom"},
                   "zoom_distances": {"initial", "load", "zoom", "topology_zoom"},
                   "window": {"initial", "load", "zoom", "topology_zoom"}}


def _wildcards(text: str) -> dict[str, float]:
    out = {}
    for part in text.split(","):
        key, _, value = part.strip().partition("=")
        if value:
            out[key] = float(value)
    return out


def target_costs(config: Mapping, target: str, costs: list | None = None) -> list:
    """The cost model's rules (`costs`, default :func:`cost.rule_costs` of `config`) that
    `snakemake <target>` runs from an empty results folder: the DEM and topology rules its
    figure's inputs come from, for the mu and rates the figure registry names."""
    from packings.figures import FIGURES, inputs_of

    if target not in FIGURES:
        return []
    spec = FIGURES[target]
    rules = set().union(*(_RULES_OF_INPUT.get(k, set()) for k in inputs_of(target)))
    zr = float(config["zoom"]["strain_rate"])
    picked = []
    for c in cost.rule_costs(dict(config)) if costs is None else costs:
        if c.rule not in rules:
            continue
        wc = _wildcards(c.wildcards)
        if "mu" in wc and spec["mu"] is not None and not any(
                math.isclose(wc["mu"], m) for m in spec["mu"]):
            continue
        if "rate" in wc and spec["rates"] != "every" and not math.isclose(wc["rate"], zr):
            continue
        picked.append(c)
    return picked


def claim_commands(config: Mapping, preset_file: str | None = None,
                   cores: int = 2) -> dict[str, tuple[str, str]]:
    """Per artefact with claims: the Snakemake command that recomputes its inputs and the
    cost model's time for it from an empty results folder on `cores` cores."""
    lead = f"snakemake --cores {cores}" + (f" --configfile {preset_file}" if preset_file else "")
    slots = max(1, cores // int(config.get("threads", 1)))
    out = {}
    from packings.figures import FIGURES

    try:
        costs = cost.rule_costs(dict(config))  # once, then picked per target
    except (KeyError, TypeError, ValueError):
        return out
    for target in FIGURES:
        seconds = cost._makespan(target_costs(config, target, costs), slots)
        out[target] = (f"{lead} {target}", f"~{human_duration(seconds)}" if seconds > 0
                       else "seconds")
    return out


def preset_file(config: Mapping, folder: str | Path = "workflow/presets") -> str | None:
    """The preset file a command needs for this run (None for the default preset)."""
    name = str(config.get("preset", "default"))
    path = Path(folder) / f"{name}.yaml"
    return None if name == "default" or not path.exists() else str(path)
