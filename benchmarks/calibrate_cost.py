"""Calibrate the cost model (`packings.workflow.cost`) from a finished preset's Snakemake benchmark files.

    python benchmarks/calibrate_cost.py results/default        # uses results/default/config.resolved.yaml

For every DEM rule it takes the measured CPU seconds, removes the model's frame and series-row
terms and divides by the particle-steps the run actually took (from its run file): the CPU
seconds per particle-step of that rule. For zoom windows it also prints the measured
dp/d(strain), which sets the predicted number of steps.
Prints them per rule kind (load/zoom x frictionless/frictional) with their median, next to the
constants in use; for topology rules, the CPU seconds per particle and frame. It changes nothing:
copy the medians into `packings/cost.py` if they moved.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import pandas as pd
import yaml

from packings.io import read_series
from packings.workflow import cost


def _measured(bench: Path, name: str) -> float | None:
    path = bench / f"{name}.tsv"
    if not path.exists():
        return None
    return float(pd.read_csv(path, sep="\t")["cpu_time"].iloc[-1])


def _name(c: cost.RuleCost) -> str:
    name = c.rule
    if c.wildcards:
        parts = dict(p.split("=") for p in c.wildcards.replace(" ", "").split(","))
        name += f"_mu{parts['mu']}" + (f"_rate{parts['rate']}" if "rate" in parts else "")
    return name


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path, help="results/<preset> of a finished run")
    args = ap.parse_args()
    config = yaml.safe_load((args.results / "config.resolved.yaml").read_text())
    bench = args.results / "benchmarks"
    n = int(config["particles"]["count"])
    per_kind: dict[tuple[str, bool], list[float]] = {}
    topo: dict[str, list[float]] = {}
    print(f"{'rule':<34}{'cpu_s':>9}{'predicted_s':>13}{'s/particle-step':>17}")
    for c in cost.rule_costs(config):
        cpu = _measured(bench, _name(c))
        if cpu is None:
            continue
        if c.rule in ("load", "zoom", "initial"):
            frictional = "mu=0," not in c.wildcards + "," and c.rule != "initial"
            # the same frame and row terms as cost._sim_seconds
            per_frame = c.frames * n * cost.SECONDS_PER_PARTICLE_FRAME
            frames_rows = per_frame
            if c.rule == "load":
                strain = c.steps * cost.time_step(config) * config["loading"]["strain_rate"]
                rows = strain / config["loading"]["series_every_strain"] + 2
            elif c.rule == "zoom":
                rows = c.frames * int(config["zoom"]["series_per_frame"])
            else:
                rows = 1
            frames_rows += rows * n * cost.SECONDS_PER_PARTICLE_ROW
            series = read_series(args.results / "sim" / f"{_name(c)}.h5")
            steps = float(series["step"].iloc[-1] - series["step"].iloc[0])
            per = max(cpu - frames_rows, 0.0) / (n * steps)
            per_kind.setdefault((c.rule, frictional), []).append(per)
            extra = ""
            if c.rule == "zoom":
                slope = (series["p"].iloc[-1] - series["p"].iloc[0]) / (
                    series["strain"].iloc[-1] - series["strain"].iloc[0])
                extra = f"  steps {steps:.0f} (predicted {c.steps}), dp/dstrain {slope:.3f}"
            print(f"{_name(c):<34}{cpu:>9.1f}{c.seconds:>13.1f}{per:>17.3g}{extra}")
        elif c.frames:
            # the constant that would have predicted this rule exactly (the model's
            # tiny-friction factor stays part of the model)
            kind = "load" if c.rule.endswith("load") else "zoom"
            topo.setdefault(kind, []).append(
                cost.SECONDS_PER_PARTICLE_TOPOLOGY_FRAME[kind] * cpu / c.seconds)
            print(f"{_name(c):<34}{cpu:>9.1f}{c.seconds:>13.1f}{'':>17}")
    print("\nmedian CPU s per particle-step (in use):")
    for key, vals in sorted(per_kind.items()):
        used = cost.SECONDS_PER_PARTICLE_STEP.get(key)
        print(f"  {key}: {statistics.median(vals):.3g}  ({used:.3g})  from {len(vals)} rules")
    for kind, vals in sorted(topo.items()):
        used = cost.SECONDS_PER_PARTICLE_TOPOLOGY_FRAME[kind]
        print(f"topology ({kind}) CPU s per particle and frame: {statistics.median(vals):.3g} "
              f"({used:.3g}) from {len(vals)} rules")
    return 0


if __name__ == "__main__":
    sys.exit(main())
