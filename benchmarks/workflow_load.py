"""Load and CPU of the zoom rules of a finished preset run, per mu: the topology rule against
the zoom DEM rule of the same window.

    python benchmarks/workflow_load.py results/default [--seed 2024]

Per rule: wall time, Snakemake's `mean_load` and `cpu_time` (benchmark file; sampled, see
`packings.workflow.usage`), and the process's own CPU and load over its whole life (the
"usage:" line of the rule's log). Prints a Markdown table; asserts nothing.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pandas as pd

from packings.workflow.usage import read_usage


def _bench(path: Path) -> dict:
    row = pd.read_csv(path, sep="\t").iloc[-1]
    return {"wall_s": float(row["s"]), "mean_load": float(row["mean_load"]),
            "cpu_time": float(row["cpu_time"])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path)
    ap.add_argument("--seed", type=int, default=None, help="realisation (default: the first)")
    args = ap.parse_args()
    seeds = sorted(args.results.glob("seed*"))
    real = args.results / f"seed{args.seed}" if args.seed is not None else seeds[0]
    rows = []
    for bench in sorted((real / "benchmarks").glob("topology_zoom_mu*_rate*.tsv")):
        m = re.match(r"topology_zoom_mu([^_]+)_rate([^.]+(?:\.[0-9]+)?(?:e-?[0-9]+)?)\.tsv",
                     bench.name)
        mu, rate = m.group(1), m.group(2)
        topo, dem = _bench(bench), _bench(real / "benchmarks" / f"zoom_mu{mu}_rate{rate}.tsv")
        own_topo = read_usage(real / "logs" / f"topology_zoom_mu{mu}_rate{rate}.log") or {}
        own_dem = read_usage(real / "logs" / f"zoom_mu{mu}_rate{rate}.log") or {}
        rows.append({
            "mu": mu, "rate": rate,
            "topology wall s": topo["wall_s"], "topology mean_load %": topo["mean_load"],
            "topology cpu_time s": topo["cpu_time"],
            "topology own CPU s": own_topo.get("cpu_s"),
            "topology own load %": own_topo.get("load_percent"),
            "zoom DEM wall s": dem["wall_s"], "zoom DEM mean_load %": dem["mean_load"],
            "zoom DEM own CPU s": own_dem.get("cpu_s"),
            "topology / DEM CPU": (own_topo["cpu_s"] / own_dem["cpu_s"]
                                   if own_topo and own_dem else None),
        })
    table = pd.DataFrame(rows)
    table["mu_value"] = table["mu"].astype(float)
    table = table.sort_values(["mu_value", "rate"]).drop(columns="mu_value")
    print(f"# {real}")
    print(table.to_markdown(index=False, floatfmt=".3g"))


if __name__ == "__main__":
    main()
