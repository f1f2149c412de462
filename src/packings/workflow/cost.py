"""Cost model: predicted wall time of every DEM and topology rule of a preset.

time = particle_steps x (seconds per particle-step, by effect set) / thread speed-up
       + frames x N x (seconds per particle and frame) + series rows x N x (...)
The constants were calibrated on this project's reference machine (2-core x86-64 VM) with
`benchmarks/bench_dem.py` and the default preset's own benchmark files; the accuracy study
reports predicted against measured times for its runs.
"""

from __future__ import annotations

import json
import math
import os
import platform
import socket
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import packings.workflow as wf
from packings.dem.scene import contact_duration, sphere_mass

# CPU seconds per particle-step, one thread, from the default preset's benchmark files (N = 1000;
# `python benchmarks/calibrate_cost.py results/default` recomputes them): loading branches (the
# part below jamming has few contacts, hence cheaper) and zoom windows (jammed).
SECONDS_PER_PARTICLE_STEP = {("load", False): 3.0e-8, ("load", True): 9.2e-8,
                             ("zoom", False): 2.8e-8, ("zoom", True): 1.35e-7,
                             ("initial", False): 1.0e-7}
# bench_dem.py at N = 4096 (Morton-numbered, phi = 0.70): 157-166 ns per particle-step, ~1.2x the
# default's N = 1000 zoom windows
LARGE_SYSTEM_FACTOR = 1.2
LARGE_SYSTEM = 4000
THREAD_SPEEDUP = {1: 1.0, 2: 1.8}  # bench_dem.py, mu = 0.1: x1.83
SECONDS_PER_PARTICLE_FRAME = 1.5e-5  # contact table + HDF5 write of one frame
SECONDS_PER_PARTICLE_ROW = 2.0e-7  # one series row (observe)
# diagrams, measures and 4 distances per frame: jammed zoom frames, and the mostly unjammed
# loading frames; for 0 < mu <= 1e-3 consecutive tangential beta1 diagrams match non-locally and
# ~40 % of their distances go to POT: ~3.5x the cost (measured 44-73 s against 15 s per zoom run)
SECONDS_PER_PARTICLE_TOPOLOGY_FRAME = {"zoom": 7.3e-5, "load": 2.9e-5}
TINY_FRICTION_TOPOLOGY_FACTOR = 3.5
# dp/d(strain) across the zoom window at p_z = 0.022 (default preset, measured per mu): the
# strain, hence the steps, a window of width dp needs; linear in mu between the table's points
DP_DSTRAIN = ((0.0, 1.11), (1e-4, 1.33), (1e-3, 1.26), (0.01, 1.33), (0.1, 1.08), (0.3, 0.99),
              (0.5, 0.95), (1.0, 0.93))


PLACEMENT_SECONDS_PER_PARTICLE = 2.0e-4


def dp_dstrain(mu: float) -> float:
    mus = [m for m, _ in DP_DSTRAIN]
    return float(np.interp(mu, mus, [v for _, v in DP_DSTRAIN]))


def _topology_seconds(kind: str, mu: float, frames: int, n: int) -> float:
    per = SECONDS_PER_PARTICLE_TOPOLOGY_FRAME[kind]
    if 0.0 < mu <= 1e-3:
        per *= TINY_FRICTION_TOPOLOGY_FACTOR
    return frames * n * per


@dataclass
class RuleCost:
    rule: str
    wildcards: str  # mu (and rate) of the job; the same for every realisation
    steps: int
    particle_steps: float
    frames: int
    seconds: float
    seed: int | None = None  # the realisation

    @property
    def minutes(self) -> float:
        return self.seconds / 60.0


def time_step(config: dict) -> float:
    d_min = float(config["particles"]["diameter_min"])
    m = sphere_mass(d_min, float(config["material"]["density"]))
    tc = contact_duration(m / 2.0, float(config["contact"]["kn"]),
                          float(config["contact"]["gamma_n"]))
    return float(config["time_step"]["fraction_of_tc"]) * tc


def _sim_seconds(n, steps, frictional, threads, frames, rows, kind="load"):
    per = SECONDS_PER_PARTICLE_STEP[(kind, bool(frictional))]
    if n >= LARGE_SYSTEM:
        per *= LARGE_SYSTEM_FACTOR
    speed = THREAD_SPEEDUP.get(threads, 1.6 * threads / 2)
    return (n * steps * per / speed + frames * n * SECONDS_PER_PARTICLE_FRAME
            + rows * n * SECONDS_PER_PARTICLE_ROW)


def rule_costs(config: dict, use_pilot: bool = True) -> list[RuleCost]:
    """Predicted cost of every simulation and topology rule of a validated preset, for every
    realisation (seed): from the preset's pilot (`packings.workflow.pilot`) where one ran on
    hardware like this machine's (DEM rules), else from the reference constants above."""
    from dataclasses import replace

    costs = [replace(c, seed=seed) for seed in wf.seeds(config)
             for c in _model_costs(wf.realisation(config, seed))]
    pilot = _pilot(config) if use_pilot else None
    if pilot is None:
        return costs
    full = {(c.rule, c.wildcards): c.seconds for c in _model_costs(config)}
    hours = predictions(config, pilot).set_index("rule")["predicted_hours"].to_dict()
    for c in costs:
        name = _dem_rule_name(c)
        if name in hours:
            # the pilot times the full rule; a realisation that does less (extra_seeds:
            # windows loads to p_z only) takes the model's share of it
            share = c.seconds / full[(c.rule, c.wildcards)] if full.get((c.rule, c.wildcards)) \
                else 1.0
            c.seconds = 3600.0 * float(hours[name]) * share
    return costs


def _pilot(config: dict):
    return load_for_this_machine(config)


def cost_source(config: dict) -> str:
    """Which numbers `rule_costs` uses, in words."""
    pilot = _pilot(config)
    if pilot is None:
        return ("reference constants (2-core x86-64 VM); run `snakemake pilot` for this "
                "machine's")
    return (f"the pilot of {pilot['date']} on {pilot['machine']['cpu']} "
            f"({pilot['machine']['cores']} cores, {pilot['machine']['host']})")


def _dem_rule_name(c: RuleCost) -> str:
    if c.rule == "initial":
        return "initial"
    values = [part.split("=")[1] for part in c.wildcards.split(", ")] if c.wildcards else []
    if c.rule == "load":
        return f"load_mu{values[0]}"
    if c.rule == "zoom":
        return f"zoom_mu{values[0]}_rate{values[1]}"
    return ""


def _phi_pz(mu: float) -> float:
    from packings.analysis.tables import reference_column

    return float(np.interp(mu, reference_column("mu"), reference_column("phi_pz")))


def _model_costs(config: dict) -> list[RuleCost]:
    n = int(config["particles"]["count"])
    dt = time_step(config)
    threads = int(config["threads"])
    prep, load, zoom = config["preparation"], config["loading"], config["zoom"]
    out = []
    if prep.get("placement", "random") == "random":
        # energy minimisation: ~200 iterations of ~1 us per particle at phi0 = 0.5
        steps, extra = 0, n * PLACEMENT_SECONDS_PER_PARTICLE
    else:
        strain = math.log(prep["phi0"] / prep["phi_start"]) / 3.0
        steps, extra = int(strain / (prep["strain_rate"] * dt)), 0.0
    if prep.get("kinetic") == "relaxed":
        steps += int(float(prep.get("relax_max_duration", 1e4)) / dt)
    out.append(RuleCost("initial", "", steps, n * steps, 1,
                        _sim_seconds(n, steps, False, threads, 1, 1, "initial") + extra))
    for mu in config["mu"]:
        # to phi_max, or to p_z where the realisation feeds only the windows (phi(p_z) from
        # the paper's Table 1)
        phi_end = _phi_pz(float(mu)) if wf.windows_only(config) else load["phi_max"]
        strain = math.log(phi_end / prep["phi0"]) / 3.0
        steps = int(strain / (load["strain_rate"] * dt))
        frames = int(strain / load["frames_every_strain"]) + 2
        rows = int(strain / load["series_every_strain"]) + 2
        out.append(RuleCost("load", f"mu={wf.label(mu)}", steps, n * steps, frames,
                            _sim_seconds(n, steps, mu > 0, threads, frames, rows)))
        out.append(RuleCost("topology_load", f"mu={wf.label(mu)}", 0, 0, frames,
                            _topology_seconds("load", float(mu), frames, n)))
    for mu, rate in wf.zoom_runs(config):
        zoom_strain = float(zoom["dp"]) / dp_dstrain(float(mu))
        frames = int(zoom_strain / float(zoom["frames_every_strain"])) + 2
        rows = frames * int(zoom["series_per_frame"])
        # the run-in is compressed at the zoom rate too, unrecorded
        steps = int((zoom_strain + float(zoom.get("run_in_strain", 0.0))) / (float(rate) * dt))
        wc = f"mu={mu}, rate={rate}"
        out.append(RuleCost("zoom", wc, steps, n * steps, frames,
                            _sim_seconds(n, steps, float(mu) > 0, threads, frames, rows,
                                         "zoom")))
        if rate == wf.label(zoom["strain_rate"]):
            out.append(RuleCost("topology_zoom", wc, 0, 0, frames,
                                _topology_seconds("zoom", float(mu), frames, n)))
    return out


def runtime_minutes(config: dict, rule: str, wildcards=None) -> int:
    """Snakemake `runtime` resource of a rule (minutes): the prediction x 1.5 + 5 min. With
    `wildcards` (mu, and rate for zoom rules), that job's own prediction; else the rule's
    largest."""
    want = None
    if wildcards is not None and "mu" in wildcards.keys():
        want = f"mu={wildcards['mu']}"
        if "rate" in wildcards.keys():
            want += f", rate={wildcards['rate']}"
    costs = [c.minutes for c in rule_costs(config)
             if c.rule == rule and (want is None or c.wildcards == want)]
    return int(math.ceil(1.5 * max(costs, default=0.0) + 5))


# A job with a wall-time limit stops its DEM this long before the limit, to save a checkpoint
# and exit (SLURM kills 30 s after its SIGTERM at the limit): 10 % of the limit, 20 s to 5 min,
# at most half of it (very short limits are for tests).
JOB_RESERVE_S = (0.1, 20.0, 300.0)
# Seconds a continuing job spends before its DEM runs (interpreter, Numba cache, the restart).
JOB_START_S = 15.0
# Retries are planned for this many times the predicted time (the prediction was 0.35-0.81 of the
# measured time on other machines).
RETRY_MARGIN = 3.0


def job_limit_s(config: dict) -> float | None:
    """The site's wall-time limit of one job (max_job_minutes) in seconds, or None."""
    minutes = config.get("max_job_minutes")
    return None if minutes is None else 60.0 * float(minutes)


def job_stop_after_s(config: dict) -> float | None:
    """Wall-time budget of a DEM job's simulation under the site's limit (None without one)."""
    limit = job_limit_s(config)
    if limit is None:
        return None
    share, low, high = JOB_RESERVE_S
    return limit - min(max(low, share * limit), high, 0.5 * limit)


def job_minutes(config: dict, rule: str, wildcards=None) -> int:
    """Snakemake `runtime` of a job: the rule's request, capped at the site's limit."""
    request = runtime_minutes(config, rule, wildcards)
    limit = job_limit_s(config)
    return request if limit is None else max(1, min(request, int(limit // 60)))


def capped_minutes(config: dict, minutes: int) -> int:
    """A fixed `runtime` request, capped at the site's limit."""
    limit = job_limit_s(config)
    return minutes if limit is None else max(1, min(minutes, int(limit // 60)))


def job_retries(config: dict, rule: str, in_cluster_job: bool = False) -> int | None:
    """Snakemake `retries` of a DEM rule under the site's limit: enough jobs in turn for
    RETRY_MARGIN times the rule's longest prediction, each continuing from the checkpoint of
    the one before; None without a limit (the profile's or command line's retries apply).
    Inside a cluster job (`in_cluster_job`: Snakemake's remote execution) the rule runs once: a
    retry there would run on past the job's limit; the submitting side resubmits."""
    if in_cluster_job:
        return 0
    budget = job_stop_after_s(config)
    if budget is None:
        return None
    longest = max((c.seconds for c in rule_costs(config) if c.rule == rule), default=0.0)
    per_job = max(budget - JOB_START_S, 0.25 * budget)
    return int(math.ceil(RETRY_MARGIN * longest / per_job)) + 2


def format_estimate(config: dict, cores: int = 2) -> str:
    costs = rule_costs(config)
    seeds = wf.seeds(config)
    lines = [f"preset {config['preset']}: N = {config['particles']['count']}, "
             f"dt = {time_step(config):.4g}, threads per rule = {config['threads']}, "
             f"{len(seeds)} realisation(s) (seeds {', '.join(map(str, seeds))})",
             f"DEM costs from {cost_source(config)}",
             f"{'rule':<15}{'wildcards':<34}{'steps':>12}{'particle-steps':>16}{'frames':>8}"
             f"{'predicted':>12}"]
    for c in costs:
        wc = ", ".join(x for x in (f"seed={c.seed}" if c.seed is not None else "", c.wildcards)
                       if x)
        lines.append(f"{c.rule:<15}{wc:<34}{c.steps:>12d}{c.particle_steps:>16.3g}"
                     f"{c.frames:>8d}{human_duration(c.seconds):>12}")
    total = sum(c.seconds for c in costs)
    threads = int(config["threads"])
    slots = max(1, cores // threads)
    lines.append(f"sum over rules: {human_duration(total)}; on {cores} cores ({slots} rule(s) at a time, "
                 f"{threads} thread(s) each): ~{human_duration(_makespan(costs, slots))}")
    lines.append(f"on a cluster (every realisation's mu chains side by side): "
                 f"~{human_duration(longest_chain(costs))} (the longest chain)")
    return "\n".join(lines)


def _makespan(costs: list[RuleCost], cores: int) -> float:
    """Greedy list schedule on `cores` of the chains initial[seed] -> load[seed, mu] ->
    zoom[seed, mu, *] (each realisation's initial run goes first, before its mu chains)."""
    firsts: dict = {}
    chains: dict[tuple, float] = {}
    for c in costs:
        if c.rule == "initial":
            firsts[c.seed] = firsts.get(c.seed, 0.0) + c.seconds
            continue
        key = (c.seed, c.wildcards.split(",")[0])
        chains[key] = chains.get(key, 0.0) + c.seconds
    loads = [0.0] * max(1, cores)
    for length in [*firsts.values(), *sorted(chains.values(), reverse=True)]:
        k = loads.index(min(loads))
        loads[k] += length
    return max(loads)


def longest_chain(costs: list[RuleCost]) -> float:
    """Seconds of the longest chain initial[seed] -> load[seed, mu] -> zoom[seed, mu, *]: the
    wall time with every chain on its own node."""
    firsts: dict = {}
    chains: dict[tuple, float] = {}
    for c in costs:
        if c.rule == "initial":
            firsts[c.seed] = firsts.get(c.seed, 0.0) + c.seconds
        else:
            key = (c.seed, c.wildcards.split(",")[0])
            chains[key] = chains.get(key, 0.0) + c.seconds
    return max((firsts.get(seed, 0.0) + length for (seed, _), length in chains.items()),
               default=sum(firsts.values()))


def human_duration(seconds: float) -> str:
    """Seconds as text: s below 2 min, min below 2 h, h below 3 days, then days."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} d"


# ---- predictions from a pilot's measurements (`packings.workflow.pilot` measures) ------------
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


def _phi_j(mu: float) -> float:
    """φ_j of the paper's Table 1 at μ (linear in log10 μ between its rows; μ = 0 its own)."""
    from packings.analysis.tables import reference_column

    mus, phis = reference_column("mu"), reference_column("phi_j")
    if mu <= 0.0:
        return float(phis[mus == 0.0][0])
    pos = mus > 0
    return float(np.interp(math.log10(mu), np.log10(mus[pos]), phis[pos]))


def _class_of(mu: float) -> str:
    return "frictionless" if float(mu) == 0.0 else "frictional"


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
    dt = time_step(config)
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
    for c in rule_costs(wf.realisation(config, wf.seeds(config)[0]), use_pilot=False):
        if c.rule == "load":
            mu = float(c.wildcards.split("=")[1])
            name = _class_of(mu)
            phi_j = min(max(_phi_j(mu), float(prep["phi0"])), float(load["phi_max"]))
            rate = float(load["strain_rate"])
            gas = math.log(phi_j / float(prep["phi0"])) / 3.0 / (rate * dt)
            jam = math.log(float(load["phi_max"]) / phi_j) / 3.0 / (rate * dt)
            seconds = n * (gas * _per_step(meas[f"load_gas/{name}"], n)
                           + jam * _per_step(meas[f"load_jammed/{name}"], n))
            seconds += c.frames * n * SECONDS_PER_PARTICLE_FRAME
            row(f"load_mu{wf.label(mu)}", [f"load_gas/{name}", f"load_jammed/{name}"],
                seconds / 3600.0)
        elif c.rule == "zoom":
            mu_text, rate_text = (part.split("=")[1] for part in c.wildcards.split(", "))
            key = _zoom_key(meas, float(mu_text), rate_text)
            seconds = c.steps * n * _per_step(meas[key], n) + c.frames * n * (
                SECONDS_PER_PARTICLE_FRAME)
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
