"""C(p_z) against the loading rate: how much of the coordination deficit against Table 1 is rate.

One loading branch per (mu, rate, seed) from the default preset's common start (random placement
at phi0, at rest; the default's contact and drag parameters), stopped at p_z. Prints C = 2M/N,
C_t (over particles with a contact), the fraction of contact-free particles and phi(p_z), and the
wall time. Runs are checkpointed files under --out, so an interrupted study continues.

    python benchmarks/coordination_rate.py --mu 0.1 --rates 1e-4 1e-5 1e-6 --seeds 2024 7
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from packings.analysis.tables import coordination_of_touching
from packings.dem.run import simulate
from packings.io import read_frame
from packings.workflow import initial_scene
from packings.workflow.preset import load_preset


def branch_scene(config: dict, mu: float, rate: float, seed: int) -> dict:
    scene = initial_scene({**config, "seed": seed})
    scene["contact"]["mu"] = float(mu)
    scene["protocol"] = [{"strain_rate": float(rate),
                          "until": {"pressure": float(config["loading"]["p_z"])}}]
    scene["output"] = {"series_every": {"strain": 1e-3}, "frames_every": {"strain": 1.0},
                       "checkpoint_every_s": 120.0}
    return scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mu", type=float, nargs="+", default=[0.1])
    ap.add_argument("--rates", type=float, nargs="+", default=[1e-4, 1e-5])
    ap.add_argument("--seeds", type=int, nargs="+", default=[2024])
    ap.add_argument("--n", type=int, default=None, help="particles (default: the preset's)")
    ap.add_argument("--out", default="results/coordination_rate")
    args = ap.parse_args()
    config = load_preset(None)
    if args.n:
        config["particles"]["count"] = args.n
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("mu,rate,seed,n,phi_pz,c_pz,c_touching,contact_free,wall_s", flush=True)
    for mu in args.mu:
        for rate in args.rates:
            for seed in args.seeds:
                path = out / f"n{config['particles']['count']}_mu{mu:g}_rate{rate:g}_s{seed}.h5"
                t0 = time.perf_counter()
                if not path.exists():
                    simulate(branch_scene(config, mu, rate, seed), path, progress=False)
                wall = time.perf_counter() - t0
                fr = read_frame(path, -1)
                con, n = fr["contacts"], fr["x"].shape[0]
                free = 1.0 - np.count_nonzero(np.bincount(
                    np.r_[con["i"], con["j"]].astype(np.int64), minlength=n)) / n
                print(f"{mu:g},{rate:g},{seed},{n},{fr['phi']:.4f},{2 * len(con) / n:.3f},"
                      f"{coordination_of_touching(con['i'], con['j'], n):.3f},{free:.4f},"
                      f"{wall:.0f}", flush=True)


if __name__ == "__main__":
    main()
