"""What accuracy costs in time: convergence and cost of every fidelity knob.

Each knob function runs small simulations (or reuses a zoom run) at several settings and returns
tidy rows: knob, setting, observable, value, reference (the finest setting of the study; for the
preparation knob the paper's Table 1), error (relative, or absolute where noted), wall_s, cpu_s,
particle_steps. Costs are measured in the same run as the errors.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager

import numpy as np
import pandas as pd

from packings.analysis.jamming import jamming_fraction
from packings.analysis.tables import PAPER_LOADING_RATE, reference_table1
from packings.dem.engine import MemorySink, Simulation, State, run_protocol
from packings.dem.prepare import random_placement
from packings.dem.run import prepare_random
from packings.dem.scene import load_scene

COLUMNS = ["knob", "setting", "observable", "value", "reference", "error", "error_kind",
           "wall_s", "cpu_s", "particle_steps"]


@contextmanager
def _timer():
    box = {}
    w0, c0 = time.perf_counter(), time.process_time()
    yield box
    box["wall_s"] = time.perf_counter() - w0
    box["cpu_s"] = time.process_time() - c0


def _scene(mu=0.1, fraction=0.02, gamma_n=0.025, gamma_b=0.0025):
    return load_scene({
        "box": {"length": 10.0}, "initial": {"file": "unused.csv"},
        "contact": {"kn": 1.0, "gamma_n": gamma_n, "kt": 0.2, "gamma_t": 0.2 * gamma_n,
                    "mu": mu},
        "background": {"gamma_b": gamma_b, "gamma_br": 0.2 * gamma_b},
        "time_step": {"fraction_of_tc": fraction},
        "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}],
    })


def _copy(st: State) -> State:
    return st.configuration()


def prepared(n: int, seed: int, phi: float = 0.5, rate: float = 1e-3) -> State:
    """Random placement at phi = 0.3, frictionless compression to `phi` (the common start)."""
    st = random_placement(n, 0.5, 1.5, 0.3, seed)
    sim = Simulation(_scene(mu=0.0), st)
    run_protocol(sim, [{"strain_rate": rate, "until": {"phi": phi}}], {}, None)
    return _copy(st)


def _rel(value, ref):
    return abs(value - ref) / abs(ref) if ref not in (0.0,) and np.isfinite(ref) else math.nan


def _rows(knob, setting, values: dict, refs: dict, cost: dict, kinds: dict | None = None):
    out = []
    for name, v in values.items():
        kind = (kinds or {}).get(name, "relative")
        ref = refs.get(name, math.nan)
        err = abs(v - ref) if kind == "absolute" else _rel(v, ref)
        out.append({"knob": knob, "setting": setting, "observable": name, "value": v,
                    "reference": ref, "error": err, "error_kind": kind, **cost})
    return out


def time_step_knob(n=250, seed=3, fractions=(0.1, 0.05, 0.02, 0.01, 0.005), duration=40.0,
                   strain=2e-3, rate=1e-4) -> tuple[pd.DataFrame, dict]:
    """dt/t_c,min: energy error of an undamped frictionless jammed packing (exact: conserved),
    and p, E_k/E_p after a short frictional compression (reference: the finest dt)."""
    jammed = prepared(n, seed, phi=0.68)
    rng = np.random.default_rng(seed)
    kick = rng.normal(scale=1e-3, size=jammed.v.shape)
    results = []
    for frac in fractions:
        st = _copy(jammed)
        st.v = kick.copy()
        with _timer() as c1:
            sim = Simulation(_scene(mu=0.0, fraction=frac, gamma_n=0.0, gamma_b=0.0), st)
            row0 = sim.observe(0.0, 0)
            e0 = row0["ek"] + row0["ep"]
            worst = 0.0
            steps = int(round(duration / sim.dt))
            chunk = max(1, steps // 200)
            done = 0
            while done < steps:
                k, _ = sim.advance(min(chunk, steps - done), 0.0)
                done += k
                r = sim.observe(0.0, 0)
                worst = max(worst, abs(r["ek"] + r["ep"] - e0) / e0)
        ps1 = steps * n
        st = _copy(jammed)
        with _timer() as c2:
            sim = Simulation(_scene(mu=0.1, fraction=frac), st)
            steps2 = int(math.ceil(strain / (rate * sim.dt)))
            sim.advance(steps2, rate)
            r = sim.observe(rate, 0)
        results.append((frac, worst, r["p"], r["ek"] / r["ep"], c1, ps1, c2, steps2 * n))
    ref = results[-1]
    rows = []
    for frac, e_err, p, ratio, c1, ps1, c2, ps2 in results:
        setting = f"1/{round(1 / frac)}"
        rows += _rows("time_step", setting, {"energy_error": e_err}, {"energy_error": 0.0},
                      {**c1, "particle_steps": ps1}, {"energy_error": "absolute"})
        rows += _rows("time_step", setting, {"p": p, "ek_ep": ratio},
                      {"p": ref[2], "ek_ep": ref[3]}, {**c2, "particle_steps": ps2})
    df = pd.DataFrame(rows, columns=COLUMNS)
    errs = [r[1] for r in results]
    orders = [math.log(errs[k] / errs[k + 1]) / math.log(fractions[k] / fractions[k + 1])
              for k in range(len(errs) - 1) if errs[k + 1] > 0 and errs[k] > 0]
    return df, {"energy_error_orders": orders}


def _load_observables(st: State, mu: float, rate: float, p_z: float, fraction=0.02):
    sim = Simulation(_scene(mu=mu, fraction=fraction), st)
    sink = MemorySink()
    sink.start({}, st.d)
    strain_every = max(rate * sim.dt, 2e-4)
    run_protocol(sim, [{"strain_rate": rate, "until": {"pressure": p_z}}],
                 {"series_every": {"strain": strain_every}}, sink)
    s = pd.DataFrame(sink.rows)
    at = s.iloc[-1]
    return {"phi_j": jamming_fraction(s["phi"], s["p_contact"], 1e-3, p_stop=float(at["p"])),
            "phi_pz": float(at["phi"]), "c_pz": float(at["c"]),
            "ek_ep_pz_over_rate2": float(at["ek"] / at["ep"]) / rate**2}, int(at["step"] - s["step"].iloc[0])


def common_start(n: int, seed: int, prep: dict | None = None) -> State:
    """The preset's common start (its `preparation` block: placement, kinetic; the schema's
    defaults where absent) for n particles."""
    p = {**PREPARATION_DEFAULTS, **(prep or {})}
    return prepare_random(preparation_scene(n, seed, f"{p['placement']}+{p['kinetic']}", p))


def loading_rate_knob(n=250, seed=3, mu=0.1, rates=(1e-3, 1e-4, 1e-5), p_z=0.022, prep=None):
    """Loading strain rate: phi_j, phi(p_z), C(p_z), E_k/E_p(p_z)/rate^2 (reference: slowest),
    from the preset's common start (`prep`: its preparation block)."""
    start = common_start(n, seed, prep)
    res = []
    for rate in rates:
        with _timer() as c:
            obs, steps = _load_observables(_copy(start), mu, rate, p_z)
        res.append((rate, obs, {**c, "particle_steps": steps * n}))
    ref = res[-1][1]
    kinds = {"phi_j": "absolute", "phi_pz": "absolute", "c_pz": "absolute"}
    rows = []
    for rate, obs, cost in res:
        rows += _rows("loading_rate", f"{rate:g}", obs, ref, cost, kinds)
    return pd.DataFrame(rows, columns=COLUMNS), {}


def system_size_knob(sizes=(250, 500, 1000), seeds=(1, 2), mu=0.1, rate=1e-4, p_z=0.022,
                     prep=None):
    """System size N: mean over seeds of phi_j, phi(p_z), C(p_z) (reference: the largest N),
    their spread over seeds, and the cost; from the preset's common start."""
    per = {}
    for n in sizes:
        vals, cost = [], {"wall_s": 0.0, "cpu_s": 0.0, "particle_steps": 0}
        for seed in seeds:
            with _timer() as c:
                obs, steps = _load_observables(common_start(n, seed, prep), mu, rate, p_z)
            vals.append(obs)
            cost["wall_s"] += c["wall_s"]
            cost["cpu_s"] += c["cpu_s"]
            cost["particle_steps"] += steps * n
        mean = {k: float(np.mean([v[k] for v in vals])) for k in ("phi_j", "phi_pz", "c_pz")}
        spread = {f"{k}_seed_std": float(np.std([v[k] for v in vals]))
                  for k in ("phi_j", "phi_pz", "c_pz")}
        per[n] = (mean, spread, cost)
    ref = per[sizes[-1]][0]
    kinds = {"phi_j": "absolute", "phi_pz": "absolute", "c_pz": "absolute"}
    rows = []
    for n, (mean, spread, cost) in per.items():
        rows += _rows("system_size", str(n), mean, ref, cost, kinds)
        rows += _rows("system_size", str(n), spread, {k: 0.0 for k in spread}, cost,
                      {k: "absolute" for k in spread})
    return pd.DataFrame(rows, columns=COLUMNS), {}


def output_interval_knob(frames: list, series: pd.DataFrame, mu: float,
                         strides=(1, 2, 4, 8)) -> tuple[pd.DataFrame, dict]:
    """Frame spacing in the zoom window: window-averaged W2 (beta0, normal and tangential) and
    the number of detected events, against the densest spacing. `frames`: list of
    FrameTopology in order; `series`: the run's series with ek_ep."""
    from dataclasses import replace

    from packings.analysis.events import EventParams, events_of_series
    from packings.topology import frame_distances

    res = []
    for stride in strides:
        sub = frames[::stride]
        with _timer() as c:
            w = {"normal": [], "tangential": []}
            for a, b in zip(sub[:-1], sub[1:], strict=True):
                for rec in frame_distances(a, b):
                    if rec.get("dim") == 0:
                        w[rec["network"]].append(rec["w2"])
        ser = series.iloc[::stride]
        # the detector's row counts scaled with the spacing: each spans the same strain
        prm = EventParams()
        prm = replace(prm, quiet_rows=max(1, round(prm.quiet_rows / stride)),
                      smooth_rows=max(1, round(prm.smooth_rows / stride)))
        found = events_of_series(ser, prm)
        events = int((found["kind"] == "event").sum()) if len(found) else 0
        obs = {"W2b0_n_mean": float(np.mean(w["normal"])) if w["normal"] else math.nan,
               "events": float(events)}
        if mu > 0 and w["tangential"]:
            obs["W2b0_t_mean"] = float(np.mean(w["tangential"]))
        res.append((stride, obs, {**c, "particle_steps": 0}))
    ref = res[0][1]
    rows = []
    for stride, obs, cost in res:
        rows += _rows("output_interval", f"x{stride}", obs, ref, cost, {"events": "absolute"})
    return pd.DataFrame(rows, columns=COLUMNS), {}


def distance_tolerance_knob(pairs: list[tuple[np.ndarray, np.ndarray]],
                            rtols=(0.0, 1e-4, 1e-3, 1e-2)) -> tuple[pd.DataFrame, dict]:
    """W2 modes on diagram pairs of consecutive frames: POT (reference), the sparse exact solver
    and its approximate modes (rtol > 0): error vs time."""
    from packings.topology import wasserstein

    with _timer() as c:
        ref = [wasserstein(a, b, method="pot") for a, b in pairs]
    rows = _rows("distance_tolerance", "pot", {"w2_sum": float(sum(ref))},
                 {"w2_sum": float(sum(ref))}, {**c, "particle_steps": 0})
    for rtol in rtols:
        with _timer() as c:
            vals = [wasserstein(a, b, method="sparse", rtol=rtol if rtol > 0 else 1e-11)
                    for a, b in pairs]
        worst = max((abs(v - r) / r for v, r in zip(vals, ref, strict=True) if r > 0),
                    default=0.0)
        label = "exact" if rtol == 0 else f"rtol={rtol:g}"
        rows.append({"knob": "distance_tolerance", "setting": label,
                     "observable": "w2_max_rel_error", "value": worst, "reference": 0.0,
                     "error": worst, "error_kind": "relative", **c, "particle_steps": 0})
    return pd.DataFrame(rows, columns=COLUMNS), {}


# the preparations the `preparation` knob compares: placement+kinetic (scene keys initial.placement
# and initial.kinetic)
PREPARATIONS = ("compress+as_compressed", "compress+quenched", "compress+relaxed",
                "random+quenched")
PREPARATION_DEFAULTS = {"placement": "random", "kinetic": "quenched", "phi0": 0.5,
                        "phi_start": 0.3, "strain_rate": 1e-3,
                        "relax_until": {"ek": 1e-10}, "relax_max_duration": 1e4,
                        "overlap_tolerance": 1e-6}


def preparation_scene(n: int, seed: int, preparation: str, prep: dict | None = None):
    """The scene of a frictionless start of n particles prepared as `preparation`
    ("placement+kinetic"), with the physics of `_scene` and the settings of `prep` (a preset's
    `preparation` block; PREPARATION_DEFAULTS for what it leaves out)."""
    placement, _, kinetic = preparation.partition("+")
    p = {**PREPARATION_DEFAULTS, **(prep or {})}
    init = {"phi": float(p["phi0"]), "phi_start": float(p["phi_start"]),
            "strain_rate": float(p["strain_rate"]), "placement": placement, "kinetic": kinetic}
    if placement == "random":
        init["overlap_tolerance"] = float(p["overlap_tolerance"])
    if kinetic == "relaxed":
        init["relax_until"] = dict(p["relax_until"])
        if "duration" not in init["relax_until"]:
            init["relax_max_duration"] = float(p["relax_max_duration"])
    base = _scene(mu=0.0).raw
    return load_scene({
        "particles": {"count": int(n), "diameter_min": 0.5, "diameter_max": 1.5,
                      "seed": int(seed)},
        "initial": init, "contact": base["contact"], "background": base["background"],
        "time_step": base["time_step"], "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}],
    })


def _add_cost(total: dict, cost: dict, particle_steps: int) -> None:
    total["wall_s"] += cost["wall_s"]
    total["cpu_s"] += cost["cpu_s"]
    total["particle_steps"] += particle_steps


def _zero_cost() -> dict:
    return {"wall_s": 0.0, "cpu_s": 0.0, "particle_steps": 0}


def _table1_refs(mu: float, rate: float) -> dict:
    """Table 1 at friction mu (NaN where the paper has no row); E_k/E_p scaled from the paper's
    rate to `rate` as the base-line's rate^2."""
    ref = reference_table1()
    match = ref[np.isclose(ref["mu"].astype(float), mu)]
    if not len(match):
        return {}
    r = match.iloc[0]
    return {"phi_j": float(r["phi_j"]), "phi_pz": float(r["phi_pz"]), "c_pz": float(r["c_pz"]),
            "ek_ep_pz": float(r["ek_ep_pz"]) * (rate / PAPER_LOADING_RATE) ** 2}


def _preparation_runs(n, seeds, mus, preparations, rate, p_z, prep):
    """{preparation: (starts, prep cost, {mu: ([observables per seed], cost)})}: each
    preparation made once per seed (frictionless), every mu loaded from it to p_z."""
    out = {}
    for name in preparations:
        starts, prep_cost, loads = [], _zero_cost(), {mu: ([], _zero_cost()) for mu in mus}
        for seed in seeds:
            record = {}
            with _timer() as c:
                start = prepare_random(preparation_scene(n, seed, name, prep), record=record)
            _add_cost(prep_cost, c, int(record["steps"]) * n)
            starts.append(record)
            for mu in mus:
                with _timer() as c:
                    obs, steps = _load_observables(_copy(start), float(mu), rate, p_z)
                obs["ek_ep_pz"] = obs.pop("ek_ep_pz_over_rate2") * rate**2
                loads[mu][0].append(obs)
                _add_cost(loads[mu][1], c, steps * n)
        out[name] = (starts, prep_cost, loads)
    return out


def preparation_knob(n=250, seeds=(1, 2), mus=(0.0, 0.1, 0.3, 1.0), preparations=PREPARATIONS,
                     rate=1e-5, p_z=0.022, prep: dict | None = None) -> tuple[pd.DataFrame, dict]:
    """Preparation of the common start (placement+kinetic, see `preparation_scene`): for each
    preparation and mu, mean over seeds of phi_j, phi(p_z), C(p_z), E_k/E_p(p_z) after a
    frictional loading at `rate` to p_z, against Table 1 (error: the distance to the paper;
    E_k/E_p against its value scaled to `rate`), their spread over seeds, and the cost
    (preparation and loading, all seeds). Per preparation also the start of the loading: E_k
    and E_p per particle, the preparation's MD time. info["table"]: the summary per
    preparation and mu (mean, seed spread, Table 1)."""
    runs = _preparation_runs(n, seeds, mus, preparations, rate, p_z, prep)
    names = ("phi_j", "phi_pz", "c_pz", "ek_ep_pz")
    kinds = {"phi_j": "absolute", "phi_pz": "absolute", "c_pz": "absolute",
             "ek_ep_pz": "relative"}
    rows, table = [], []
    for name, (starts, prep_cost, loads) in runs.items():
        start = {"start_ek": float(np.mean([r["ek"] for r in starts])) / n,
                 "start_ep": float(np.mean([r["ep"] for r in starts])) / n,
                 "preparation_time": float(np.mean([r["relax"]["time"] if "relax" in r else 0.0
                                                    for r in starts]))}
        rows += _rows("preparation", name, start, {k: 0.0 for k in start}, prep_cost,
                      {k: "absolute" for k in start})
        for mu, (vals, cost) in loads.items():
            mean = {k: float(np.mean([v[k] for v in vals])) for k in names}
            spread = {f"{k}_seed_std": float(np.std([v[k] for v in vals])) for k in names}
            total = {k: prep_cost[k] + cost[k] for k in cost}
            refs = _table1_refs(float(mu), rate)
            setting = f"{name} mu={float(mu):g}"
            rows += _rows("preparation", setting, mean, refs, total, kinds)
            rows += _rows("preparation", setting, spread, {k: 0.0 for k in spread}, total,
                          {k: "absolute" for k in spread})
            table.append({"preparation": name, "mu": float(mu), **mean, **spread,
                          **{f"ref_{k}": v for k, v in refs.items()}, "wall_s": total["wall_s"]})
    return pd.DataFrame(rows, columns=COLUMNS), {"table": pd.DataFrame(table)}
