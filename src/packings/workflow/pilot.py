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
import os
import platform
import resource
import socket
import time
from pathlib import Path

import numpy as np
import pandas as pd

import packings.workflow as wf
from packings.workflow import cost

BUDGET_S = 30.0  # wall seconds of each measurement
QUICK_RATE = 1e-4  # strain rate of the quick compression to p_z
COLUMNS = ("rule", "particles", "threads", "steps_measured", "seconds_measured",
           "predicted_hours", "mem_mb", "measurement")


def machine() -> dict:
    """What identifies the hardware a pilot ran on (a cluster's nodes share it)."""
    model = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                         model)
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count() or 1, "host": socket.gethostname()}


def _max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _phi_j(mu: float) -> float:
    """φ_j of the paper's Table 1 at μ (linear in log10 μ between its rows; μ = 0 its own)."""
    from packings.analysis.tables import reference_column

    mus, phis = reference_column("mu"), reference_column("phi_j")
    if mu <= 0.0:
        return float(phis[mus == 0.0][0])
    pos = mus > 0
    return float(np.interp(math.log10(mu), np.log10(mus[pos]), phis[pos]))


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


def _class_of(mu: float) -> str:
    return "frictionless" if float(mu) == 0.0 else "frictional"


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


def _per_step(m: dict, n: int) -> float:
    return m["seconds"] / max(m["steps"] * n, 1)


def _zoom_key(measurements: dict, mu: float, rate: str) -> str:
    name = _class_of(mu)
    key = f"zoom/{name}/{rate}"
    if key in measurements:
        return key
    # a μ of the class measured at another rate: the per-step cost hardly depends on the rate
    return next(k for k in measurements if k.startswith(f"zoom/{name}/"))


def predictions(config: dict, pilot: dict) -> pd.DataFrame:
    """pilot.csv: one row per DEM rule with the measurement it is predicted from, then the
    predicted total over rules and the longest chain initial -> load -> zooms of one μ."""
    n = int(config["particles"]["count"])
    threads = int(config["threads"])
    meas = pilot["measurements"]
    dt = cost.time_step(config)
    prep, load = config["preparation"], config["loading"]
    rows = []

    def row(rule, key_list, hours):
        used = [meas[k] for k in key_list]
        rows.append({"rule": rule, "particles": n, "threads": threads,
                     "steps_measured": int(sum(u["steps"] for u in used)),
                     "seconds_measured": round(sum(u["seconds"] for u in used), 2),
                     "predicted_hours": hours,
                     "mem_mb": round(max(u["mem_mb"] for u in used)),
                     "measurement": " + ".join(key_list)})

    row("initial", ["initial"], meas["initial"]["seconds"] / 3600.0)
    chains: dict[str, float] = {}
    # one realisation's rules (each seed's are the same)
    for c in cost.rule_costs(wf.realisation(config, wf.seeds(config)[0]), use_pilot=False):
        if c.rule == "load":
            mu = float(c.wildcards.split("=")[1])
            name = _class_of(mu)
            phi_j = min(max(_phi_j(mu), float(prep["phi0"])), float(load["phi_max"]))
            rate = float(load["strain_rate"])
            gas = math.log(phi_j / float(prep["phi0"])) / 3.0 / (rate * dt)
            jam = math.log(float(load["phi_max"]) / phi_j) / 3.0 / (rate * dt)
            seconds = n * (gas * _per_step(meas[f"load_gas/{name}"], n)
                           + jam * _per_step(meas[f"load_jammed/{name}"], n))
            seconds += c.frames * n * cost.SECONDS_PER_PARTICLE_FRAME
            row(f"load_mu{wf.label(mu)}", [f"load_gas/{name}", f"load_jammed/{name}"],
                seconds / 3600.0)
        elif c.rule == "zoom":
            mu_text, rate_text = (part.split("=")[1] for part in c.wildcards.split(", "))
            key = _zoom_key(meas, float(mu_text), rate_text)
            seconds = c.steps * n * _per_step(meas[key], n) + c.frames * n * (
                cost.SECONDS_PER_PARTICLE_FRAME)
            row(f"zoom_mu{mu_text}_rate{rate_text}", [key], seconds / 3600.0)
        else:
            continue
        mu_label = c.wildcards.split(",")[0].split("=")[1]
        chains[mu_label] = chains.get(mu_label, 0.0) + rows[-1]["predicted_hours"]
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    integers = ["particles", "threads", "steps_measured", "mem_mb"]
    total = float(table["predicted_hours"].sum())
    first = float(table.loc[table["rule"] == "initial", "predicted_hours"].iloc[0])
    longest = max(chains, key=chains.get)
    extra = pd.DataFrame([
        {"rule": "total (sum of rules)", "predicted_hours": total,
         "measurement": f"{len(table)} DEM rules"},
        {"rule": "longest chain", "predicted_hours": first + chains[longest],
         "measurement": f"initial -> load -> zoom at mu = {longest}"}], columns=list(COLUMNS))
    out = pd.concat([table, extra], ignore_index=True)
    return out.astype({k: "Int64" for k in integers})


def write(config: dict, pilot: dict, folder: str | Path) -> pd.DataFrame:
    """pilot.csv (the table) and pilot.json (the measurements, for `packings estimate`)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = predictions(config, pilot)
    table.to_csv(folder / "pilot.csv", index=False, float_format="%.6g")
    (folder / "pilot.json").write_text(json.dumps(pilot, indent=1))
    return table


def pilot_path(config: dict, root: str | Path = ".") -> Path:
    return Path(root) / "results" / str(config["preset"]) / "pilot" / "pilot.json"


def load_for_this_machine(config: dict, root: str | Path = ".") -> dict | None:
    """The preset's pilot, if one ran on hardware like this machine's (same CPU model and core
    count: this machine, or a cluster's nodes when the workflow runs on one of them), with the
    preset's N and threads; else None."""
    path = pilot_path(config, root)
    if not path.is_file():
        return None
    try:
        pilot = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    here, there = machine(), pilot.get("machine", {})
    same = (here["cpu"], here["cores"]) == (there.get("cpu"), there.get("cores"))
    fits = (pilot.get("particles"), pilot.get("threads")) == (
        int(config["particles"]["count"]), int(config["threads"]))
    return pilot if same and fits else None
