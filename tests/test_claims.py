"""The claims table: every criterion on a synthetic case where it holds and one where it fails,
the table on a synthetic run (written as the analysis rules write it), robustness to missing
inputs, and the report captions that show the verdicts."""

from __future__ import annotations

import math
import re
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
import pytest
from docutils.core import publish_parts

from packings.analysis import claims as C
from packings.analysis.tables import reference_table1
from packings.workflow.notes import cost_notes
from packings.workflow.preset import load_preset

ROOT = Path(__file__).resolve().parents[1]
MUS = [0.0, 1e-4, 1e-3, 0.01, 0.1, 0.3, 0.5, 1.0]
MU_POS = MUS[1:]


# ---------------------------------------------------------------------------------------------
# criteria: one case where each holds, one where it fails
# ---------------------------------------------------------------------------------------------

def _events_run(spike_at_events: bool):
    a = np.arange(40, dtype=float)
    b = a + 1
    w = np.ones(40) + 0.01 * np.arange(40) % 3
    es, ee = np.array([10.0, 25.0]), np.array([12.0, 27.0])
    if spike_at_events:
        w[[10, 11, 25, 26]] = 10.0
    else:
        w[[3, 33]] = 10.0
    return a, b, w, es, ee


def _slide_run(dips: bool):
    v = 0.5 + 0.001 * np.sin(np.arange(200))
    starts, ends = np.array([50, 120]), np.array([60, 130])
    quiet = np.ones(200, dtype=bool)
    for s, e in zip(starts, ends, strict=True):
        quiet[s:e] = False
        if dips:
            v[s:e] = 0.25
    return v, starts, ends, quiet


CASES = {
    "falls_with_mu": (dict(mu=MUS, values=[8, 7, 6, 5, 4, 3, 2, 1], sigma=0.1),
                      dict(mu=MUS, values=[1, 2, 3, 4, 5, 6, 7, 8], sigma=0.1)),
    "rises_with_mu": (dict(mu=MU_POS, values=np.array(MU_POS) ** 0.5, sigma=0.001, log=True),
                      dict(mu=MU_POS, values=np.array(MU_POS) ** -0.5, sigma=0.001, log=True)),
    "constant_with_mu": (dict(mu=MU_POS, values=[1.0, 1.02, 0.98, 1.01, 0.99, 1.0, 1.01],
                              sigma=0.05),
                         dict(mu=MU_POS, values=[1.0, 1.02, 0.98, 1.5, 0.99, 1.0, 1.01],
                              sigma=0.05)),
    "rises_then_flat": (dict(mu=MU_POS, values=[1, 1.2, 1.4, 1.6, 2.0, 2.0, 2.01], sigma=0.02),
                        dict(mu=MU_POS, values=[1, 1.2, 1.4, 1.6, 2.0, 2.5, 3.0], sigma=0.02)),
    "falls_then_flat": (dict(mu=MU_POS, values=[3, 2.8, 2.6, 2.4, 2.0, 2.0, 1.99], sigma=0.02),
                        dict(mu=MU_POS, values=[3, 2.8, 2.6, 2.4, 2.0, 1.5, 1.0], sigma=0.02)),
    "constant_within": (dict(values=[0.055, 0.0565, 0.057], target=0.056, tol=0.002,
                             sigma=0.0002),
                        dict(values=[0.055, 0.050, 0.057], target=0.056, tol=0.002,
                             sigma=0.0002)),
    "within_factor": (dict(value=0.012, target=0.01, factor=3, sigma=0.001),
                      dict(value=0.2, target=0.01, factor=3, sigma=0.001)),
    "slope_between": (dict(x=[1, 10, 100], y=[1, 0.1, 0.01], lo=-1.3, hi=-0.7),
                      dict(x=[1, 10, 100], y=[1, 1.1, 1.2], lo=-1.3, hi=-0.7)),
    "power_law_slope": (dict(x=[1e-7, 1e-6, 1e-5], y=[1e-12, 1e-10, 1e-8], expect=2, tol=0.3,
                             sigma=[1e-14, 1e-12, 1e-10]),
                        dict(x=[1e-7, 1e-6, 1e-5], y=[1e-12, 1e-11, 1e-10], expect=2, tol=0.3,
                             sigma=[1e-14, 1e-13, 1e-12])),
    "ratio_at_least": (dict(a=150, b=25, factor=3), dict(a=30, b=25, factor=3)),
    "count_between": (dict(n=1, lo=1, hi=2), dict(n=5, lo=1, hi=2)),
    "positive_mean": (dict(values=[2, 3, 2, 1, 3, 2]), dict(values=[-2, -3, -2, -1, -3, -2])),
    "collapses": (dict(values=[0.05, 0.06, 0.055], factor=2),
                  dict(values=[0.05, 0.5, 0.055], factor=2)),
    "peaks_coincide": (dict(runs=[_events_run(True)]), dict(runs=[_events_run(False)])),
    "drops_during_events": (dict(runs=[_slide_run(True)]), dict(runs=[_slide_run(False)])),
    "undershoots_by_mu": (dict(mu=MUS, n_undershoots=[0, 3, 2, 4, 3, 0, 0, 0],
                               n_events=[5, 5, 5, 5, 4, 2, 2, 1]),
                          dict(mu=MUS, n_undershoots=[2, 1, 2, 2, 3, 0, 0, 1],
                               n_events=[5, 5, 5, 5, 4, 2, 2, 1])),
    "undershoots_at_slow_rates": (dict(rates=[1e-4, 1e-5, 1e-6], n_undershoots=[0, 1, 3],
                                       n_events=[2, 3, 3]),
                                  dict(rates=[1e-4, 1e-5, 1e-6], n_undershoots=[2, 1, 0],
                                       n_events=[2, 3, 3])),
    "at_or_above_baseline": (dict(values=[7.7e-9, 3e-11], baselines=[1e-11, 6e-12], depth=10),
                             dict(values=[7.7e-9, 3e-13], baselines=[1e-11, 6e-12],
                                  depth=10)),
}

# criteria whose other outcome is that the paper contradicts itself, not that the run fails
NOT_FAILS = {"at_or_above_baseline": C.PAPER_INCONSISTENT}


def test_every_criterion_of_the_registry_has_cases():
    assert set(C.CRITERIA) == set(CASES)
    assert {c.function for c in C.CLAIMS} <= set(C.CRITERIA)


@pytest.mark.parametrize("name", sorted(CASES))
def test_criterion_holds_on_its_case_and_fails_on_the_other(name):
    fn = C.CRITERIA[name]
    good, bad = CASES[name]
    v = fn(**good)
    assert v.verdict == C.HOLDS, (name, v)
    assert v.value
    v = fn(**bad)
    assert v.verdict == NOT_FAILS.get(name, C.FAILS), (name, v)
    assert v.why


def test_trends_inside_the_spread_and_too_few_points_are_not_resolved():
    noisy = C.falls_with_mu(MUS, [1.0, 1.1, 0.9, 1.05, 0.95, 1.0, 1.02, 0.98], sigma=0.5)
    assert noisy.verdict == C.UNRESOLVED and "spread" in noisy.why
    few = C.rises_with_mu([0.1, 1.0], [1.0, 2.0], sigma=0.1)
    assert few.verdict == C.UNRESOLVED and "3 values" in few.why
    step = C.falls_with_mu(MUS, [8, 7, 6, 9, 4, 3, 2, 1], sigma=0.1)
    assert step.verdict == C.FAILS and "0.001 -> 0.01" in step.why
    straddle = C.constant_within([0.0575], 0.056, 0.002, sigma=0.001)
    assert straddle.verdict == C.UNRESOLVED
    two = C.power_law_slope([1e-6, 1e-5], [1e-12, 1e-10], 2, 0.3)
    assert two.verdict == C.UNRESOLVED and "spread" in two.why
    assert C.ratio_at_least(3, 0, 2).verdict == C.HOLDS
    assert C.ratio_at_least(math.nan, 1, 2).verdict == C.UNRESOLVED
    # undershoots after none of 12 events where the paper has them after each: fails; after
    # none of 2 events: too few to tell
    assert C.undershoots_by_mu(MUS, [0] * 8, [3] * 8).verdict == C.FAILS
    assert C.undershoots_by_mu(MUS, [0] * 8, [0, 1, 0, 0, 1, 0, 0, 0]).verdict == C.UNRESOLVED
    assert C.undershoots_by_mu(MUS, [0] * 8, [0] * 8).verdict == C.UNRESOLVED


def test_no_single_precise_point_decides_a_slope():
    """Seven points on a rising line with a spread of 0.05 and one far-off point known 100x
    better: a 1/sigma^2 fit would follow that point; the unweighted fit keeps the rise."""
    mu = MU_POS
    values = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, -1.0]
    sigma = [0.05] * 6 + [0.0005]
    assert C.rises_with_mu(mu[:6], values[:6], sigma[:6]).verdict == C.HOLDS
    v = C.rises_with_mu(mu, values, sigma)
    assert v.verdict != C.HOLDS  # the last step falls: not a rise, but not decided by it alone
    slope, err, _ = C._fit(np.log10(mu), np.array(values), np.array(sigma))
    weighted = np.polyfit(np.log10(mu), values, 1, w=1 / np.array(sigma))[0]
    assert abs(slope - np.polyfit(np.log10(mu), values, 1)[0]) < 1e-12
    assert weighted < slope  # the weighted fit is pulled down by the one precise point
    assert err > 0


def test_a_constant_with_errors_too_wide_is_not_resolved_and_many_values_do_not_fail_by_chance():
    wide = C.constant_with_mu(MU_POS, [1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0], sigma=0.3)
    assert wide.verdict == C.UNRESOLVED and "too wide" in wide.why
    rng = np.random.default_rng(0)
    verdicts = [C.constant_with_mu(MU_POS, 1 + 0.01 * rng.standard_normal(7), 0.01).verdict
                for _ in range(400)]
    false_fails = verdicts.count(C.FAILS) / len(verdicts)
    assert false_fails < 0.03  # one chi-square test at p = 0.01, not 7 tests at 2 sigma


def _bottleneck_run(points: int, ratio: float, n: int = 1000):
    frames = pd.DataFrame({"frame": np.arange(20)})
    dist = pd.DataFrame([{"frame_a": k, "frame_b": k + 1, "network": "normal", "dim": dim,
                          "w2": 0.1, "bottleneck": 0.1 / ratio} for k in range(19)
                         for dim in (0, 1)])
    meas = pd.DataFrame([{"frame": f, "network": "normal", "dim": dim, "n_generators": points}
                         for f in frames["frame"] for dim in (0, 1)])
    d = C.RunData(config={"particles": {"count": n}, "zoom": {"strain_rate": 1e-6}})
    d.zoom[(0.1, 1e-6)] = {"distances": dist, "measures": meas}
    return d


def _bottleneck(data):
    claim = next(c for c in C.CLAIMS if c.id == "F8d")
    return claim.compute(data)


def test_the_bottleneck_claim_is_paper_inconsistent_where_the_definitions_bound_the_ratio():
    """W2/bottleneck <= sqrt(2 (n_A + n_B)): diagrams of 150 points at N = 1000 allow at most
    sqrt(4 x 150 x 4.1) = 50 at the paper's N, short of the paper's 100."""
    v = _bottleneck(_bottleneck_run(150, 8.0))
    assert v.verdict == C.PAPER_INCONSISTENT
    assert "4096" in v.why and "cannot occur" in v.why
    assert _bottleneck(_bottleneck_run(30000, 300.0)).verdict == C.HOLDS
    assert _bottleneck(_bottleneck_run(30000, 5.0)).verdict == C.FAILS
    broken = _bottleneck(_bottleneck_run(150, 40.0))  # above sqrt(600) = 24.5
    assert broken.verdict == C.FAILS and "wrong" in broken.why


def test_claims_say_how_to_reproduce_them(config, synthetic):
    from packings.workflow.notes import claim_commands

    commands = claim_commands(config)
    assert commands["fig07"][0] == "snakemake --cores 2 fig07"
    assert commands["table1"][0] == "snakemake --cores 2 table1"
    assert commands["fig07"][1].startswith("~") and commands["fig01"][1] == "seconds"
    t = C.claims_table(C.load_inputs(config, synthetic), commands=commands).set_index("id")
    assert t.loc["F7a", "command"] == "snakemake --cores 2 fig07"
    assert t.loc["T1a", "command"] == "snakemake --cores 2 table1"
    assert (t["cost"].str.len() > 0).all()
    paper = claim_commands({**config, "preset": "paper"}, "workflow/presets/paper.yaml")
    assert paper["fig08"][0] == "snakemake --cores 2 --configfile workflow/presets/paper.yaml fig08"


def test_mu_axis_puts_zero_a_decade_below_the_smallest_mu():
    assert C.mu_axis([0.0, 1e-4, 1.0]).tolist() == pytest.approx([-5.0, -4.0, 0.0])


# ---------------------------------------------------------------------------------------------
# a synthetic run in which the paper's claims hold
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def config():
    return load_preset(None, base=ROOT / "config.yaml")


def _label(x):
    return f"{float(x):g}"


# The synthetic run has two versions: with the paper's effects at the paper's magnitude
# (`effect=True`: every claim must hold) and with every effect removed or reversed (the null:
# no claim may hold). Noise levels are the default run's: window means with the batch-means
# errors measured there (W2 about 15 %, counts and sizes 0.1-0.6 %).

NULL_TABLE1 = {"phi_j": 0.62, "phi_pz": 0.665, "ek_ep_pz": 1e-10, "c_pz": 7.0}


def _p_of_phi(phi, phi_j, mu, effect=True):
    above = 0.4 * np.clip(phi - phi_j, 0, None) ** 1.1
    return np.where(phi > phi_j, above, 1e-5 * (1 + 5 * mu if effect else 1.0))


def _table1_rows(effect: bool) -> pd.DataFrame:
    ref = reference_table1()
    if effect:
        return ref
    null = ref.copy()
    for col, value in NULL_TABLE1.items():
        null[col] = value
    return null


def _write_loading(a: Path, rng, effect: bool):
    ref = _table1_rows(effect)
    rows = []
    for _, r in ref.iterrows():
        mu, phi_j = float(r["mu"]), float(r["phi_j"])
        phi = np.linspace(0.5, 0.82, 800)
        p = _p_of_phi(phi, phi_j, mu, effect) * np.exp(0.01 * rng.standard_normal(phi.size))
        above = phi > phi_j
        below = 10 / (1 + 100 * mu) if effect else 10.0
        ek_ep = np.where(above, r["ek_ep_pz"], below)
        ek_ep = ek_ep * np.exp(0.05 * rng.standard_normal(phi.size))
        c = np.where(above, r["c_pz"] + 20 * (phi - phi_j - 0.056), 1.0)
        stage = (np.cumsum(p >= 0.022) > 0).astype(int)
        pd.DataFrame({"step": np.arange(phi.size), "phi": phi, "p": p, "p_contact": p,
                      "stage": stage, "c": c + 0.01 * rng.standard_normal(phi.size),
                      "ek": ek_ep, "ep": 1.0, "ea": 1.3e-6, "ek_ep": ek_ep,
                      "ea_ep": 1.3e-6}).to_csv(a / f"load_mu{_label(mu)}_series.csv",
                                               index=False)
        grid = np.arange(0.5, 0.8201, 0.002)
        tp_n = 100 * _p_of_phi(grid, phi_j, mu, effect)
        tp_t = 100 * (mu if effect else 0.01) * _p_of_phi(grid, 0.55, 0.0)
        for k, f in enumerate(grid):
            for net, tp in (("normal", tp_n[k]), ("tangential", tp_t[k])):
                for dim in (0, 1):
                    rows.append({"frame": k, "network": net, "dim": dim, "phi": f, "mu": mu,
                                 "total_persistence_force":
                                     tp * (1 + dim) * math.exp(0.01 * rng.standard_normal())})
    measures = pd.DataFrame(rows)
    for mu, g in measures.groupby("mu"):
        g.to_csv(a / f"load_mu{_label(mu)}_measures.csv", index=False)
    t1 = ref.copy()
    t1["phi_pz"] = t1["phi_j"] + (0.056 if effect else 0.045)
    t1["phi_j_fit_spread"] = 0.0004
    # the paper's own Table 1 beside the run's (T1g): far below the base-line in the null
    t1["ref_ek_ep_pz"] = reference_table1()["ek_ep_pz"] * (1.0 if effect else 1e-4)
    t1.to_csv(a / "table1.csv", index=False)


EVENTS = {0.0: 6, 1e-4: 6, 1e-3: 6, 0.01: 6, 0.1: 4, 0.3: 2, 0.5: 2, 1.0: 1}
EXTRA_EVENTS = {1e-4: 1, 1e-5: 3, 1e-7: 3}


def _zoom_series(mu, rate, n_events, rng, effect=True, n=600):
    strain = np.linspace(0, 0.0037, n)
    t = strain / rate
    if effect:  # base-line falling with mu and growing as rate^2
        base = 1e-7 / (1 + 10 * mu) * (rate / 1e-6) ** 2
    else:
        base = 1e-7 * (rate / 1e-6)
    ratio = base * np.exp(0.05 * rng.standard_normal(n))
    level = (1 / (1 + 100 * mu) if mu > 0 else 1.0) if effect else 0.3
    p_slide = level * (1 + 0.001 * rng.standard_normal(n))
    starts = [30 + k * (n - 60) // n_events for k in range(n_events)]
    events = []
    jump = 1e3 if effect else 20.0
    for k, s in enumerate(starts):
        peak = s + 1
        # a decay in time (the paper) or in strain (the null: t_r ~ 1 / rate)
        t_r = 5.0 * (1.0 if effect else 1e-6 / rate) * math.exp(0.05 * rng.standard_normal())
        stop = starts[k + 1] if k + 1 < len(starts) else n
        dt = t[peak:stop] - t[peak]
        ratio[peak:stop] += base * jump * np.exp(-dt / t_r)
        ratio[s] = min(30.0, jump) * base
        above = np.flatnonzero(ratio[peak:stop] < 2 * base)
        end = peak + (int(above[0]) + 2 if above.size else stop - peak)
        end = min(end, stop)
        if effect:
            p_slide[s:end] = 0.5 * level
        under = effect and (0 < mu < 0.3) and rate <= 1e-6
        events.append({"kind": "event", "start": s, "peak": peak, "end": end,
                       "strain_start": strain[s], "strain_peak": strain[peak],
                       "strain_end": strain[min(end, n - 1)], "ratio_peak": ratio[peak],
                       "base": base, "jump": ratio[peak] / base, "complete": end < n,
                       "undershoot": under})
    r_ea = (0.034 - 0.005 * mu) * (4096 / 1000) ** (2 / 3) * (1.0 if effect else 10.0)
    series = pd.DataFrame({"step": np.arange(n), "t": t, "strain": strain,
                           "p": 0.022 + 0.004 * strain / strain[-1], "ek": ratio, "ep": 1.0,
                           "ea": base / r_ea, "ek_ep": ratio, "p_slide": p_slide})
    return series, pd.DataFrame(events)


def _zoom_frames(series, events, mu, rng, effect=True):
    rows = series.iloc[::5].reset_index(drop=True)
    frames = pd.DataFrame({"frame": np.arange(len(rows)), "step": rows["step"],
                           "t": rows["t"], "strain": rows["strain"], "fn_mean": 1.0,
                           "ft_mean": 0.5 * mu})
    if effect:  # contacts gained while quiet, lost in events
        gained, lost = rng.integers(2, 5, len(rows)), rng.integers(0, 2, len(rows))
    else:
        gained, lost = rng.integers(0, 3, len(rows)), rng.integers(0, 3, len(rows))
    for s in events["start"]:
        k = int(s) // 5 + 1
        if k < len(rows):
            gained[k], lost[k] = (5, 40) if effect else (5, 5)
    frames["gained"], frames["lost"] = gained, lost
    return frames


DIAGRAM_POINTS = 30000  # large enough for W2/bottleneck = 300 (the bound: sqrt(4 x 30000))


def _w2(net: str, mu: float, effect: bool) -> float:
    if not effect:  # no collapse, no tangential/normal contrast
        return 0.05 * (1 + 10 * mu)
    return 0.05 * (1.2 - 0.2 * mu) if net == "normal" else 0.5 / (1 + 1000 * mu) ** 0.6


def _zoom_distances(frames, events, mu, rng, effect=True):
    rows = []
    a, b = frames["strain"].to_numpy()[:-1], frames["strain"].to_numpy()[1:]
    hit = np.zeros(a.size, dtype=bool)
    for s, e in zip(events["strain_start"], events["strain_end"], strict=True):
        hit |= (b >= s) & (a <= e)
    for k in range(a.size):
        for net in ("normal", "tangential"):
            if net == "tangential" and mu == 0:
                continue
            for dim in (0, 1):
                w = _w2(net, mu, effect) * ((5.0 if effect else 0.8) if hit[k] else 1.0)
                w *= math.exp(0.1 * rng.standard_normal())
                rows.append({"frame_a": k, "frame_b": k + 1, "network": net, "dim": dim,
                             "w2": w, "bottleneck": w / (300 if effect else 5), "mu": mu})
    return pd.DataFrame(rows)


def _zoom_measures(frames, mu):
    nets = ("normal",) if mu == 0 else ("normal", "tangential")
    return pd.DataFrame([{"frame": f, "network": net, "dim": dim,
                          "n_generators": DIAGRAM_POINTS}
                         for f in frames["frame"] for net in nets for dim in (0, 1)])


def _write_zoom(a: Path, rng, config, effect: bool):
    zr = float(config["zoom"]["strain_rate"])
    events_of = EVENTS if effect else dict.fromkeys(EVENTS, 4)
    runs = [(mu, zr, events_of[mu]) for mu in MUS]
    runs += [(0.1, r, n if effect else 4) for r, n in EXTRA_EVENTS.items()]
    for mu, rate, n_ev in runs:
        stem = a / f"zoom_mu{_label(mu)}_rate{_label(rate)}"
        series, events = _zoom_series(mu, rate, n_ev, rng, effect)
        frames = _zoom_frames(series, events, mu, rng, effect)
        series.to_csv(f"{stem}_series.csv", index=False)
        events.to_csv(f"{stem}_events.csv", index=False)
        frames.to_csv(f"{stem}_frames.csv", index=False)
        pd.DataFrame([{"n_events": len(events), "n_undershoots": int(events["undershoot"].sum()),
                       "transient_rows": 0, "quiet_fraction": 0.8}]).to_csv(
            f"{stem}_event_summary.csv", index=False)
        if rate == zr:
            _zoom_distances(frames, events, mu, rng, effect).to_csv(f"{stem}_distances.csv",
                                                                    index=False)
            _zoom_measures(frames, mu).to_csv(f"{stem}_measures.csv", index=False)
    lost = 150 if effect else 25
    pd.DataFrame({"x": [0.1, 0.2], "y": 0.0, "z": 0.0, "d": 1.0, "gained": [True, False],
                  "lost": [False, True], "frame_a": 3, "frame_b": 9, "contacts_gained": 40,
                  "contacts_lost": 45, "frame_peak": 4, "contacts_gained_rearrangement": 25,
                  "contacts_lost_rearrangement": lost}).to_csv(a / "event_particles.csv",
                                                               index=False)


# relative batch-means error of each window mean (the default run's medians)
WINDOW_ERROR = {"F_n": 0.002, "F_t/mu": 0.002, "W2": 0.15, "other": 0.004}


def _window_profiles(mu: np.ndarray, effect: bool) -> dict:
    """quantity: (mean, scaled_mean) per mu > 0, with the paper's effect or without."""
    knee = np.minimum(mu, 0.3)
    flat = np.ones_like(mu)
    if effect:
        return {
            "F_n": (1 + 0.1 * np.log10(knee / 1e-4), flat),
            "F_t/mu": (np.where(mu >= 0.1, 0.1 / mu, 0.5 * mu ** -0.3),) * 2,
            "W2b0_n": (0.06 * mu ** -0.1,) * 2, "W2b1_n": (0.07 * mu ** -0.1,) * 2,
            "W2b0_t": (0.5 * mu ** -0.6,) * 2, "W2b1_t": (0.6 * mu ** -0.6,) * 2,
            "TP0_n": (2 * knee ** -0.05, flat), "TP1_n": (3 * knee ** -0.05, flat),
            "TP0_t": (mu ** -0.3,) * 2, "TP1_t": (2 * mu ** -0.3,) * 2,
            "NG0_n": (0.15 * flat,) * 2, "NG1_n": (1.3 * knee ** -0.03,) * 2,
            "NG0_t": (0.1 * mu ** 0.05,) * 2, "NG1_t": (1.2 * knee ** -0.03,) * 2,
            "L0_n": (0.4 * flat,) * 2, "L1_n": (0.8 * knee ** 0.03,) * 2,
            "L0_t": (0.3 * mu ** -0.1,) * 2, "L1_t": (0.5 * mu ** -0.1,) * 2,
        }
    trend = 1 + 0.2 * np.log10(mu / 1e-4)  # where the paper says constant
    return {
        "F_n": (1.2 * flat, trend), "F_t/mu": (np.where(mu >= 0.1, 0.3, 1e-3 / mu), 0.3 * flat),
        **{q: (flat,) * 2 for q in ("W2b0_n", "W2b1_n", "W2b0_t", "W2b1_t", "TP0_t", "TP1_t",
                                    "NG1_n", "NG0_t", "NG1_t", "L1_n", "L0_t", "L1_t")},
        "TP0_n": (flat, trend), "TP1_n": (flat, trend), "NG0_n": (0.15 * trend,) * 2,
        "L0_n": (0.4 * trend,) * 2,
    }


def _window_rows(rng, effect: bool = True):
    mu = np.array(MU_POS)
    rows = []
    for q, (mean, scaled) in _window_profiles(mu, effect).items():
        rel = WINDOW_ERROR.get(q, WINDOW_ERROR["W2" if q.startswith("W2") else "other"])
        for m, v, s in zip(mu, mean, scaled, strict=True):
            v = v * (1 + rel * rng.standard_normal())
            s = s * (1 + rel * rng.standard_normal())
            rows.append({"mu": m, "quantity": q, "mean": v, "std": 5 * rel * v, "n": 190,
                         "scaled_mean": s, "scaled_std": 5 * rel * s, "se": rel * v,
                         "scaled_se": rel * s, "se_dof": 7, "n_realisations": 1})
    rows.append({"mu": 0.0, "quantity": "F_n", "mean": 1.0, "std": 0.01, "n": 190,
                 "scaled_mean": 1.3, "scaled_std": 0.01, "se": 0.002, "scaled_se": 0.002,
                 "se_dof": 7, "n_realisations": 1})
    return pd.DataFrame(rows)


def _synthetic_run(root: Path, config, effect: bool) -> Path:
    a = root / f"seed{config['seed']}" / "analysis"  # the one realisation's tables
    a.mkdir(parents=True)
    rng = np.random.default_rng(4)
    _write_loading(a, rng, effect)
    _write_zoom(a, rng, config, effect)
    (root / "analysis").mkdir()
    (a / "table1.csv").rename(root / "analysis/table1.csv")  # the tables over realisations
    _window_rows(rng, effect).to_csv(root / "analysis/window_averages.csv", index=False)
    return root


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory, config):
    return _synthetic_run(tmp_path_factory.mktemp("claims") / "results" / "synthetic", config,
                          effect=True)


@pytest.fixture(scope="module")
def null_synthetic(tmp_path_factory, config):
    return _synthetic_run(tmp_path_factory.mktemp("null") / "results" / "synthetic", config,
                          effect=False)


@pytest.fixture(scope="module")
def table(synthetic, config):
    return C.claims_table(C.load_inputs(config, synthetic, cost_notes(config)))


@pytest.fixture(scope="module")
def null_table(null_synthetic, config):
    return C.claims_table(C.load_inputs(config, null_synthetic, cost_notes(config)))


# claims whose other outcome is that the paper contradicts itself (a check of the paper's
# statements against each other)
NULL_VERDICT = {"T1g": {C.PAPER_INCONSISTENT}}


@pytest.mark.parametrize("claim", [c.id for c in C.CLAIMS])
def test_claim_holds_with_the_paper_s_effect(table, claim):
    row = table.set_index("id").loc[claim]
    assert row["verdict"] == C.HOLDS, (claim, row["run"], row["why"])


@pytest.mark.parametrize("claim", [c.id for c in C.CLAIMS])
def test_claim_does_not_hold_without_the_effect(null_table, claim):
    row = null_table.set_index("id").loc[claim]
    allowed = NULL_VERDICT.get(claim, {C.FAILS, C.UNRESOLVED})
    assert row["verdict"] in allowed, (claim, row["verdict"], row["run"])
    assert row["run"] not in ("no data", "not computed"), (claim, row["why"])


def test_input_paths_name_every_table_the_analysis_rules_write(config, synthetic):
    paths = C.input_paths(config, synthetic)
    assert len(paths["zoom_series"]) == len(MUS) + 3
    assert len(paths["zoom_distances"]) == len(MUS)
    for kind in ("table1", "load_series", "load_measures", "zoom_series", "zoom_events",
                 "zoom_frames", "zoom_summary", "zoom_distances", "window", "event_particles"):
        assert all(Path(p).exists() for p in paths[kind]), kind


def test_claims_table_on_a_synthetic_run(table):
    assert list(table.columns) == C.COLUMNS
    assert len(table) >= 20 and table["id"].is_unique
    assert set(table["verdict"]) <= set(C.VERDICTS)
    other = table[table["verdict"] != C.HOLDS]
    assert (other["why"].str.len() > 0).all()
    assert not table["run"].isin(["no data", "not computed"]).any(), \
        table[table["run"].isin(["no data", "not computed"])][["id", "why"]].to_string()
    assert (table["verdict"] == C.HOLDS).all(), other[["id", "run", "why"]].to_string()


def test_claims_cover_the_figures_the_issue_names():
    figs = {f for c in C.CLAIMS for f in c.figures}
    assert {f"fig{k:02d}" for k in range(2, 19)} <= figs and "table1" in figs


def test_a_fast_run_fails_or_leaves_the_rate_claims_unresolved_with_a_cost(synthetic, config,
                                                                            tmp_path):
    data = C.load_inputs(config, synthetic, cost_notes(config))
    data.zoom = {k: v for k, v in data.zoom.items() if k[1] == data.zoom_rate}
    t = C.claims_table(data).set_index("id")
    assert t.loc["F6a", "verdict"] == C.UNRESOLVED
    assert "1e-09" in t.loc["F6a", "why"] and "predicted" in t.loc["F6a", "why"]


def test_missing_inputs_give_not_resolved_with_a_reason(config, tmp_path):
    t = C.claims_table(C.load_inputs(config, tmp_path / "absent"))
    assert len(t) == len(C.CLAIMS)
    assert (t["verdict"] == C.UNRESOLVED).all()
    assert (t["why"].str.len() > 0).all()


def test_absent_columns_and_files_never_crash(config, synthetic, tmp_path):
    part = tmp_path / "results" / "part"
    (part / "analysis").mkdir(parents=True)
    for f in (synthetic / "analysis").glob("*.csv"):
        df = pd.read_csv(f)
        if "series" in f.name:
            df = df.drop(columns=["p_slide", "ea", "t"], errors="ignore")
        if "distances" in f.name:
            df = df.drop(columns=["bottleneck"])
        if "mu0.1_" in f.name and "frames" in f.name:
            continue
        df.to_csv(part / "analysis" / f.name, index=False)
    (part / "analysis" / "window_averages.csv").write_text("")
    t = C.claims_table(C.load_inputs(config, part))
    assert set(t["verdict"]) <= set(C.VERDICTS)
    assert not (t["run"] == "not computed").any(), t[t["run"] == "not computed"].to_string()
    assert (t[t["verdict"] != C.HOLDS]["why"].str.len() > 0).all()


def test_cost_notes_quote_the_cost_model(config):
    notes = cost_notes(config, load_preset(ROOT / "workflow/presets/paper.yaml",
                                             base=ROOT / "config.yaml"))
    assert {"zoom_rate", "slow_rates", "loading_rate", "size"} <= set(notes)
    assert "predicted" in notes["zoom_rate"] and "1e-08" in notes["zoom_rate"]
    assert "paper.yaml" in notes["size"]


# ---------------------------------------------------------------------------------------------
# Markdown, caption fragments and the report captions
# ---------------------------------------------------------------------------------------------

def test_markdown_lists_every_claim(table, config):
    md = C.claims_markdown(table, config)
    assert md.startswith("# Claims")
    assert all(f"| {i} |" in md for i in table["id"])
    assert f"{len(table)} claims" in md


def _render(text: str) -> str:
    parts = publish_parts(text, writer="html",
                          settings_overrides={"report_level": 2, "halt_level": 2})
    return parts["body"]


@pytest.mark.parametrize("name", [f"fig{k:02d}" for k in range(2, 19)] + ["table1"])
def test_caption_fragment_is_clean_rst(table, name):
    html = _render(C.caption_rst(table, name))
    for i in C.claim_ids(name):
        assert i in html


class _Record:
    def __init__(self, target):
        self.target = target


class _Snakemake:
    config = {"preset": "synthetic"}


@pytest.mark.parametrize("name", [f"fig{k:02d}" for k in range(2, 19)])
def test_report_caption_names_its_claims_and_includes_their_verdicts(table, name, tmp_path,
                                                                     monkeypatch):
    raw = (ROOT / "workflow" / "report" / f"{name}.rst").read_text()
    ids = C.claim_ids(name)
    assert f"checked on this figure: {', '.join(ids)}." in raw
    caps = tmp_path / "results" / "synthetic" / "claims" / "captions"
    caps.mkdir(parents=True)
    (caps / f"{name}.rst").write_text(C.caption_rst(table, name))
    monkeypatch.chdir(tmp_path)
    env = jinja2.Environment(trim_blocks=True, lstrip_blocks=True)  # as Snakemake's report
    with_claims = env.from_string(raw).render(snakemake=_Snakemake,
                                              files=[_Record("claims.md")])
    html = _render(with_claims)
    assert "Verdicts on this run" in html and C.HOLDS in html
    without = _render(env.from_string(raw).render(snakemake=_Snakemake, files=[]))
    assert "snakemake claims" in without and "Verdicts on this run" not in without


def test_event_counts_are_summed_over_realisations_and_say_how_many(config, synthetic,
                                                                    tmp_path):
    """Two realisations: the event-count claims add both windows' events and rest on both;
    a claim on one realisation's series says it rests on one."""
    import shutil

    root = tmp_path / "results" / "two"
    shutil.copytree(synthetic, root)
    shutil.copytree(root / f"seed{config['seed']}", root / "seed99")
    for summary in (root / "seed99/analysis").glob("*_event_summary.csv"):
        df = pd.read_csv(summary)
        df["n_events"] += 1
        df.to_csv(summary, index=False)
    two = {**config, "seeds": [config["seed"], 99]}
    both = C.claims_table(C.load_inputs(two, root)).set_index("id")
    one = C.claims_table(C.load_inputs(config, synthetic)).set_index("id")
    assert both.loc["F4a", "n_realisations"] == 2 and one.loc["F4a", "n_realisations"] == 1
    assert "summed over 2 realisations" in both.loc["F4a", "run"]
    n1 = [int(x) for x in re.findall(r": (\d+)", one.loc["F4a", "run"].split("(")[1])]
    n2 = [int(x) for x in re.findall(r": (\d+)", both.loc["F4a", "run"].split("(")[1])]
    assert n2 == [2 * a + 1 for a in n1]
    assert both.loc["F4b", "n_realisations"] == 2
    per_run = both[both["n_realisations"] == 1]
    assert len(per_run) and set(both["n_realisations"]) == {1, 2}


def test_a_window_without_a_plateau_gives_no_base_line(config, synthetic):
    """A zoom window whose quiet E_k/E_p still decays (2 decades from its first half to its
    second) is left out of the base-line fits, and the claim says so."""
    data = C.load_inputs(config, synthetic)
    s = data.run(0.1, 1e-5)["series"].copy()
    s["ek_ep"] = s["ek_ep"] * np.logspace(2, -2, len(s))
    data.zoom[(0.1, 1e-5)] = {**data.run(0.1, 1e-5), "series": s}
    v = next(c for c in C.CLAIMS if c.id == "F6a").compute(data)
    assert "1e-05: " in v.value and "no plateau" in v.value.split("1e-05: ")[1].split(",")[0]
    assert "3 points" in v.value and v.verdict != C.FAILS  # fitted on the other three rates
    assert abs(C._drift(data.run(0.1, 1e-5))) > C.PLATEAU_DRIFT
    assert abs(C._drift(data.run(0.1, 1e-6))) < C.PLATEAU_DRIFT


def test_the_registry_is_data_and_names_a_bad_entry(tmp_path):
    """claims.yaml declares every claim; an unknown quantity kind or criterion is named with
    the claim; a criterion's text is written from its parameters."""
    good = {"id": "X1", "section": "5", "figures": ["fig10"], "statement": "s",
            "quantity": {"kind": "window", "name": "F_n", "mu_max": 0.3},
            "criterion": {"name": "slope_between", "lo": -1.3, "hi": -0.7}}
    path = tmp_path / "claims.yaml"
    import yaml

    path.write_text(yaml.safe_dump({"claims": [good]}))
    (claim,) = C.load_claims(path)
    assert "[-1.3, -0.7]" in claim.criterion.text and "μ ≤ 0.3" in claim.quantity
    for key, bad, fragment in (("quantity", {"kind": "nothing"}, "quantity kind 'nothing'"),
                               ("criterion", {"name": "nothing"}, "criterion 'nothing'")):
        path.write_text(yaml.safe_dump({"claims": [{**good, key: bad}]}))
        with pytest.raises(ValueError, match=fragment) as err:
            C.load_claims(path)
        assert "X1" in str(err.value)
    assert len(C.load_claims()) == len(C.CLAIMS) == 60
