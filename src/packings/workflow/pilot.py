"""The pilot: every kind of DEM rule of a preset, run for a short fixed budget on the preset's own
N, parameters and thread count, from a state of the kind the rule runs on; its speed gives the
preset's predicted cost on this machine.

Measured (wall seconds per particle-step, at the preset's thread count):
- `initial`: the whole preparation (placement and compression), run to its end;
- loading below jamming: the prepared packing compressed at the loading rate;
- loading above jamming and the zoom windows at each rate: a packing compressed quickly
  (QUICK_RATE) to p_z stands in for the loading's jammed part and the zoom's start;
each for μ = 0 (no tangential code) and for one frictional μ (0.1 where the preset has it), the
two kernels whose step costs differ (×2.15 in `benchmarks/bench_dem.py`). A loading branch is
predicted as its gas part (φ0 → φ_j of Table 1) and its jammed part (φ_j → φ_max) at their own
speeds; frames and series rows at the cost model's constants.
"""

from __future__ import annotations

import json
import math
import resource
import time
from pathlib import Path

import pandas as pd

import packings.workflow as wf

# the predictions from a pilot's measurements live with the cost model, which reads them
from packings.workflow.cost import (  # noqa: F401
    COLUMNS,
    _class_of,
    _phi_j,
    load_for_this_machine,
    machine,
    pilot_path,
    predictions,
)

BUDGET_S = 30.0  # wall seconds of each measurement
QUICK_RATE = 1e-4  # strain rate of the quick compression to p_z



def _max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _classes(config: dict) -> dict[str, float]:
    """The μ measured for each kernel class: 'frictionless' (μ = 0) and 'frictional'."""
    mus = [float(m) for m in config["mu"]]
    out = {}
    if any(m == 0.0 for m in mus):
        out["frictionless"] = 0.0
    frictional = [m for m in mus if m > 0.0]
    if frictional:
        out["frictional"] = min(frictional, key=lambda m: abs(math.log10(m) - math.log10(0.1)))
    return out


def _advance_for(sim, rate: float, budget_s: float) -> tuple[int, float]:
    """Steps at `rate` for about `budget_s` of wall time: (steps, seconds)."""
    import numba as nb

    from packings.dem.runtime import ThreadGovernor

    governor = ThreadGovernor(sim.threads, sim.state.n, adapt=False)
    nb.set_num_threads(sim.threads)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < budget_s:
        chunk = governor.steps(sim.threads)
        t_chunk = time.perf_counter()
        done, _ = sim.advance(chunk, rate)
        governor.record(sim.threads, done, time.perf_counter() - t_chunk)
        steps += done
    return steps, time.perf_counter() - t0


def measure(config: dict, budget_s: float = BUDGET_S, log=None) -> dict:
    """Run the pilot's measurements; returns {key: {steps, seconds, mem_mb, ...}} and the
    states' facts (φ at p_z of the quick compression)."""
    from packings.dem.engine import Simulation, run_protocol
    from packings.dem.run import initial_state
    from packings.dem.scene import load_scene

    def say(text):
        if log is not None:
            print(f"{time.strftime('%H:%M:%S')} pilot: {text}", file=log, flush=True)

    n = int(config["particles"]["count"])
    threads = int(config["threads"])
    out: dict = {}
    base = load_scene(wf.initial_scene(config))
    record: dict = {}
    t0 = time.perf_counter()
    prepared = initial_state(base, threads=threads, record=record)
    seconds = time.perf_counter() - t0
    out["initial"] = {"steps": int(record.get("steps", 0)), "seconds": seconds,
                      "mem_mb": _max_rss_mb()}
    say(f"preparation of {n} particles: {seconds:.1f} s")
    load_rate = float(config["loading"]["strain_rate"])
    p_z = float(config["loading"]["p_z"])
    for name, mu in _classes(config).items():
        # the loading's parameters (its restart file is not read: the state is given)
        scene = load_scene(wf.loading_scene(config, mu, "pilot-start.h5"))
        sim = Simulation(scene, prepared.configuration(), threads=threads)
        sim.advance(1, load_rate)  # compiles the kernel outside the measurement
        steps, seconds = _advance_for(sim, load_rate, budget_s)
        out[f"load_gas/{name}"] = {"steps": steps, "seconds": seconds, "mem_mb": _max_rss_mb(),
                                   "mu": mu}
        say(f"mu = {mu:g}, loading below jamming: {steps} steps in {seconds:.1f} s")
        t_quick = time.perf_counter()
        run_protocol(sim, [{"strain_rate": QUICK_RATE, "until": {"pressure": p_z}}], {}, None)
        say(f"mu = {mu:g}, quick compression to p_z at {QUICK_RATE:g}: phi = "
            f"{sim.state.phi():.4f} in {time.perf_counter() - t_quick:.1f} s")
        # the packing relaxes from the quick compression first (unmeasured: just after it, its
        # particles still move fast and the neighbour lists expire ~1.7x as often), then goes
        # on at each rate in turn (it moves by < 1e-3 in strain)
        _advance_for(sim, load_rate, budget_s / 2)
        rates = [("load_jammed", load_rate)] + [
            ("zoom", float(r)) for m, r in wf.zoom_runs(config) if math.isclose(float(m), mu)]
        for kind, rate in rates:
            steps, seconds = _advance_for(sim, rate, budget_s)
            key = f"{kind}/{name}" + (f"/{wf.label(rate)}" if kind == "zoom" else "")
            out[key] = {"steps": steps, "seconds": seconds, "mem_mb": _max_rss_mb(), "mu": mu,
                        "rate": rate}
            say(f"mu = {mu:g}, {kind} at {rate:g}: {steps} steps in {seconds:.1f} s")
    return {"machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "particles": n, "threads": threads, "budget_s": budget_s, "measurements": out}


def write(config: dict, pilot: dict, folder: str | Path) -> pd.DataFrame:
    """pilot.csv (the table) and pilot.json (the measurements, for `packings estimate`)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = predictions(config, pilot)
    table.to_csv(folder / "pilot.csv", index=False, float_format="%.6g")
    (folder / "pilot.json").write_text(json.dumps(pilot, indent=1))
    return table


