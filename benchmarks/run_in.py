"""Where a zoom window's start transient ends, against the run-in (`zoom.run_in_strain`).

For every mu of a preset and every run-in length, the zoom window at the zoom rate from the
preset's own loading branches (results/<preset>/seed<S>/sim/load_mu*.h5, made by the workflow),
then: the share of the window's strain before E_k/E_p first comes within 2x of its base-line
(`settled`), E_k/E_p over the base-line at 10 % of the window (`at_10pct`; NaN where an event
is under way there), the event detector's start transient (`transient`), the drift of the quiet
rows from the first half to the second (decades), events, and the wall time with the run-in's
share. Runs are kept under --out (an interrupted study continues; rerunning reuses them).

    python benchmarks/run_in.py results/default --run-in 0 5e-4 1e-3 --dp 0.002
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd
import yaml

import packings.workflow as wf
from packings.analysis.events import EventParams, events_of_series, settling
from packings.analysis.runs import series_table
from packings.dem.run import simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="results/<preset> of a run with its loadings")
    ap.add_argument("--run-in", type=float, nargs="+", default=[0.0, 5e-4, 1e-3])
    ap.add_argument("--mu", type=float, nargs="+", default=None, help="default: the preset's")
    ap.add_argument("--seed", type=int, default=None, help="default: the preset's first")
    ap.add_argument("--dp", type=float, default=None,
                    help="window width (default: the preset's zoom.dp)")
    ap.add_argument("--out", type=Path, default=None, help="default: RESULTS/run_in")
    args = ap.parse_args()
    config = yaml.safe_load((args.results / "config.resolved.yaml").read_text())
    seed = args.seed if args.seed is not None else wf.seeds(config)[0]
    out = args.out or args.results / "run_in"
    out.mkdir(parents=True, exist_ok=True)
    if args.dp is not None:
        config["zoom"]["dp"] = args.dp
    rate = float(config["zoom"]["strain_rate"])
    rows = []
    for mu in args.mu or config["mu"]:
        load = (Path(wf.realisation_dir(args.results, seed)) / "sim"
                / f"load_mu{wf.label(mu)}.h5").resolve()
        for run_in in args.run_in:
            cfg = {**config, "zoom": {**config["zoom"], "run_in_strain": float(run_in)}}
            name = f"zoom_mu{wf.label(mu)}_runin{wf.label(run_in)}_dp{wf.label(cfg['zoom']['dp'])}"
            scene_path, run = out / f"{name}.yaml", out / f"{name}.h5"
            scene = wf.zoom_scene(cfg, mu, rate, load)
            scene_path.write_text(yaml.safe_dump(scene, sort_keys=False))
            t0 = time.perf_counter()
            if not run.exists():
                summary = simulate(scene_path, run, progress=False)
                wall = summary["wall_s"] if isinstance(summary, dict) and "wall_s" in summary \
                    else time.perf_counter() - t0
            else:
                wall = float("nan")
            series = series_table(run)
            events = events_of_series(series, EventParams.from_config(config.get("events")))
            s = settling(series, events)
            strain_window = float(series["strain"].iloc[-1] - series["strain"].iloc[0])
            row = {"mu": mu, "run_in_strain": run_in, "settled": s["settled_fraction"],
                   "at_10pct": s["ratio_at"], "event_at_10pct": s["event_at"],
                   "transient": s["transient_fraction"], "drift": s["drift"],
                   "events": int((events["kind"] == "event").sum()) if len(events) else 0,
                   "window_strain": strain_window, "wall_s": wall,
                   "run_in_share": run_in / (run_in + strain_window)}
            rows.append(row)
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items()), flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(out / "run_in.csv", index=False)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
