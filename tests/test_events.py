"""The event detector on synthetic E_k/E_p series whose events, decays, transients and
undershoots are known by construction (rows 2e-6 apart in strain, like the default zoom)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from packings.analysis import EventParams, detect_events, event_summary

N = 2000
STRAIN = 0.1 + 2e-6 * np.arange(N)
P = np.linspace(0.022, 0.026, N)
BASE = 1e-9


def _noisy(logr, sigma=0.05, seed=0):
    return 10.0 ** (logr + sigma * np.random.default_rng(seed).standard_normal(logr.size))


def _decay(start, peak_decades, rows_per_decade, logr):
    """An event at `start`: a jump by `peak_decades`, then an exponential decay back."""
    k = np.arange(N - start)
    logr[start:] = np.maximum(logr[start:], np.log10(BASE) + peak_decades - k / rows_per_decade)
    return logr


def _events(ratio, **kw):
    return detect_events(P, ratio, STRAIN, EventParams(**kw))


def test_one_event_with_a_long_noisy_decay_is_one_event():
    logr = _decay(800, 5.0, 60.0, np.full(N, np.log10(BASE)))
    # the decay oscillates by a factor ~30 (as the real data do): no fragments
    ripple = np.where(np.arange(N) > 800, 0.75 * np.sin(np.arange(N) / 3.0), 0.0)
    ripple[np.arange(N) > 800 + 5 * 60] = 0.0
    ev = _events(_noisy(logr + ripple))
    events = ev[ev.kind == "event"]
    assert len(events) == 1 and len(ev) == 1
    e = events.iloc[0]
    assert 795 <= e.start <= 800 and e.complete
    assert 800 + 4 * 60 < e.end < 800 + 6 * 60
    assert 0.8e5 < e.jump < 1e5 * 10**0.8  # the jump, times the ripple at the peak
    assert not e.undershoot


def test_start_transient_is_reported_not_counted():
    logr = _decay(0, 3.0, 80.0, np.full(N, np.log10(BASE)))
    series = pd.DataFrame({"p": P, "strain": STRAIN, "ek_ep": _noisy(logr), "ek": 1.0,
                           "ea": 30.0})
    ev = _events(series["ek_ep"])
    assert ev.kind.tolist() == ["transient"]
    assert 2.5 * 80 < ev.end.iloc[0] < 3.5 * 80
    s = event_summary(series, ev).iloc[0]
    assert s.n_events == 0 and s.transient_rows == ev.end.iloc[0]
    assert s.transient_end_strain == pytest.approx(ev.end.iloc[0] * 2e-6, rel=0.02)
    assert s.baseline_ek_ep == pytest.approx(BASE, rel=0.05)
    assert s.baseline_ek_ea == pytest.approx(1 / 30)
    # an event after the transient is still found
    ev2 = _events(_noisy(_decay(1200, 4.0, 40.0, logr.copy())))
    assert ev2.kind.tolist() == ["transient", "event"] and 1195 <= ev2.start.iloc[1] <= 1200


def test_undershoot_is_found_with_its_depth_and_recovery():
    logr = _decay(700, 4.0, 30.0, np.full(N, np.log10(BASE)))
    # the decay overshoots to 0.2 x base-line, then climbs back over 300 rows
    k = np.arange(N)
    dip = np.where((k >= 700 + 120) & (k < 700 + 420), -0.7 * np.sin(np.pi * (k - 820) / 300),
                   0.0)
    logr[700 + 120:] = np.where(dip[700 + 120:] < 0, np.log10(BASE) + dip[700 + 120:],
                                logr[700 + 120:])
    ev = _events(_noisy(logr))
    e = ev[ev.kind == "event"].iloc[0]
    assert e.undershoot
    assert e.undershoot_depth == pytest.approx(10 ** -0.7, rel=0.25)
    assert e.strain_min == pytest.approx(STRAIN[970], abs=40 * 2e-6)
    assert 0.3 * 150 * 2e-6 < e.strain_recovery < 150 * 2e-6
    assert e.base == pytest.approx(BASE, rel=0.1)


def test_undershoot_cut_short_by_the_window_end_is_still_found():
    logr = _decay(1500, 4.0, 30.0, np.full(N, np.log10(BASE)))
    k = np.arange(N)
    # down to 0.2 x base-line at row 1700, back up two thirds of the dip by the last row
    climb = -0.7 + 0.47 * (k - 1700) / (N - 1 - 1700)
    logr = np.where(k >= 1700, np.log10(BASE) + climb, logr)
    logr[1620:1700] = np.minimum(logr[1620:1700], np.log10(BASE) - 0.7 * (k[1620:1700] - 1620) / 80)
    e = _events(_noisy(logr)).query("kind == 'event'").iloc[0]
    assert e.undershoot and np.isnan(e.strain_recovery)
    assert e.undershoot_depth == pytest.approx(10 ** -0.7, rel=0.3)


def test_plain_decay_and_a_drop_that_stays_are_not_undershoots():
    plain = _decay(700, 4.0, 30.0, np.full(N, np.log10(BASE)))
    stays = plain.copy()
    stays[900:] = np.log10(0.2 * BASE)  # a new, lower level: never climbs back
    for logr in (plain, stays):
        e = _events(_noisy(logr)).query("kind == 'event'").iloc[0]
        assert not e.undershoot


def test_noise_alone_gives_no_events_and_two_jumps_give_two():
    logr = np.full(N, np.log10(BASE))
    assert len(_events(_noisy(logr, sigma=0.3, seed=4))) == 0
    two = _decay(1500, 3.0, 20.0, _decay(500, 3.0, 20.0, logr.copy()))
    ev = _events(_noisy(two))
    assert ev.kind.tolist() == ["event", "event"]
    assert ev.peak.tolist() == pytest.approx([500, 1500], abs=3)


def test_base_line_comes_from_the_quiet_rows_only():
    # a third of the window is one slow decay: a plain median would sit far above the base-line
    logr = _decay(700, 5.0, 250.0, np.full(N, np.log10(BASE)))
    series = pd.DataFrame({"p": P, "strain": STRAIN, "ek_ep": _noisy(logr), "ek": 1.0,
                           "ea": 1.0})
    assert np.median(series.ek_ep) > 2 * BASE
    ev = _events(series.ek_ep)
    e = ev.iloc[0]
    assert e.base == pytest.approx(BASE, rel=0.1)
    assert event_summary(series, ev).baseline_ek_ep.iloc[0] == pytest.approx(BASE, rel=0.05)


def test_empty_and_constant_series():
    assert detect_events([], []).empty
    ev = detect_events(P, np.full(N, BASE), STRAIN)
    assert ev.empty
    # rows with E_p = 0 (ratio 0) are neither base-line nor event: the same event is found
    logr = _decay(1200, 3.0, 20.0, np.full(N, np.log10(BASE)))
    ratio = _noisy(logr)
    holes = ratio.copy()
    holes[::7] = 0.0
    holes[1000:1100] = np.nan
    ev, ev_holes = detect_events(P, ratio, STRAIN), detect_events(P, holes, STRAIN)
    assert ev.kind.tolist() == ev_holes.kind.tolist() == ["event"]
    assert abs(int(ev.peak.iloc[0]) - int(ev_holes.peak.iloc[0])) <= 1
    assert detect_events(P, np.zeros(N), STRAIN).empty


def test_params_come_from_the_preset_schema():
    from packings.workflow.preset import load_preset

    cfg = load_preset(None)
    prm = EventParams.from_config(cfg["events"])
    assert prm == EventParams()
    with pytest.raises(TypeError):
        EventParams.from_config({"threshold": 10, "unknown": 1})


def test_event_particles_count_the_rearrangement_apart_from_the_decay(monkeypatch):
    """Frame A before the largest event, the first frame after its peak, frame B after its
    end: contacts lost in the rearrangement (A -> peak) are not hidden by those regained while
    the decay recompresses (A -> B)."""
    import packings.io
    from packings.analysis.events import event_particles, peak_frame

    n = 6
    ring = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
    contacts = {0: ring, 1: ring, 2: ring[:2], 3: ring[:2], 4: ring[:2] + [(3, 5), (2, 4)]}

    def frame(k):
        i, j = (np.array(c, dtype=int) for c in zip(*contacts[k], strict=True))
        return {"x": np.zeros((n, 3)), "d": np.ones(n), "contacts": {"i": i, "j": j}}

    monkeypatch.setattr(packings.io, "iter_frames", lambda run, ks: (frame(k) for k in ks))
    frames = pd.DataFrame({"frame": range(5), "strain": [0.0, 1.0, 2.0, 3.0, 4.0],
                           "step": range(5)})
    events = pd.DataFrame([{"kind": "event", "jump": 50.0, "strain_start": 1.2,
                            "strain_peak": 1.6, "strain_end": 3.5}])
    assert peak_frame(frames, events) == 2
    ep = event_particles("run.h5", frames, events)
    row = ep.iloc[0]
    assert (row["frame_a"], row["frame_peak"], row["frame_b"]) == (1, 2, 4)
    assert (row["contacts_lost_rearrangement"], row["contacts_gained_rearrangement"]) == (3, 0)
    assert (row["contacts_lost"], row["contacts_gained"]) == (3, 2)
