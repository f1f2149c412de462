"""Events in the paper's terms (Sec. 4.2): a jump of E_k/E_p far above its base-line starts an
episode, and the decay that follows belongs to it; the base-line is estimated from the quiet
stretches only; the relaxation left over from the loading rate at the start of a window is a
transient, reported and never counted as an event; an undershoot is a post-event minimum well
below the pre-event base-line."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

EVENT_COLUMNS = ["kind", "start", "peak", "end", "p_start", "p_peak", "p_end", "strain_start",
                 "strain_peak", "strain_end", "ratio_peak", "base", "jump", "complete",
                 "undershoot", "undershoot_depth", "p_min", "strain_min", "strain_recovery"]
SUMMARY_COLUMNS = ["n_events", "n_undershoots", "transient_rows", "transient_end_strain",
                   "quiet_fraction", "baseline_ek_ep", "baseline_ek_ea"]


@dataclass(frozen=True)
class EventParams:
    """How episodes are found; strains are converted to rows with the series' own spacing.

    threshold: an event starts where E_k/E_p exceeds threshold x base-line (and the local noise
    band, `noise_sigmas` robust standard deviations of the quiet rows). end_factor: the episode
    ends once the ratio stays below end_factor x base-line (or the noise band) for `quiet_rows`
    rows. baseline_strain: width of the running median over quiet rows. smooth_rows: running
    median used for the post-event minimum. undershoot_depth: a minimum below this fraction of
    the pre-event base-line (mean over `pre_event_strain` of quiet rows), and below its noise,
    that climbs back to `recovery_fraction` of that base-line before the next episode (or, cut
    short by it or by the window's end, climbs back at least half of the dip) is an undershoot
    (the paper's decay below the plateau, then a slower return to it)."""

    threshold: float = 10.0
    end_factor: float = 2.0
    quiet_rows: int = 15
    noise_sigmas: float = 5.0
    baseline_strain: float = 5.0e-4
    smooth_rows: int = 11
    undershoot_depth: float = 0.5
    pre_event_strain: float = 2.0e-4
    recovery_fraction: float = 0.8

    @classmethod
    def from_config(cls, cfg: dict | None) -> EventParams:
        return cls(**(cfg or {}))


def _log_ratio(ratio) -> np.ndarray:
    """log10 E_k/E_p; NaN where the ratio is undefined (E_p = 0 gives 0: no contacts), so
    such rows are neither base-line nor event."""
    r = np.asarray(ratio, dtype=float)
    ok = np.isfinite(r) & (r > 0)
    return np.log10(np.where(ok, r, 1.0), where=ok, out=np.full(r.shape, np.nan))


def _rows(strain_width: float, strain: np.ndarray, minimum: int) -> int:
    step = float(np.median(np.diff(strain))) if strain.size > 1 else 0.0
    if not np.isfinite(step) or step <= 0:
        return minimum
    return max(minimum, int(round(strain_width / step)))


def quiet_baseline(logr: np.ndarray, quiet: np.ndarray, window: int) -> np.ndarray:
    """Running median (centred, `window` rows) of log10 E_k/E_p over the quiet rows only,
    interpolated across episodes and held constant beyond the first and last quiet rows."""
    if not (quiet & np.isfinite(logr)).any():
        finite = logr[np.isfinite(logr)]
        return np.full(logr.shape, float(np.median(finite)) if finite.size else 0.0)
    s = pd.Series(np.where(quiet, logr, np.nan))
    med = s.rolling(window, center=True, min_periods=1).median()
    return med.interpolate(limit_direction="both").to_numpy()


def _noise(logr, base, quiet) -> float:
    """Robust standard deviation of the quiet rows about the base-line (log10 units)."""
    dev = (logr - base)[quiet]
    dev = dev[np.isfinite(dev)]
    if dev.size < 5:
        return 0.0
    return float(1.4826 * np.median(np.abs(dev - np.median(dev))))


def _episode_end(logr: np.ndarray, level: float, k: int, quiet_rows: int) -> int:
    """First row from k on that opens `quiet_rows` consecutive rows at or below `level` (the
    series length when the episode runs to the end)."""
    n = logr.size
    run = 0
    for q in range(k, n):
        run = run + 1 if not logr[q] > level else 0
        if run >= quiet_rows:
            return q - quiet_rows + 1
    return n


def _transient_end(logr, margin: float, window: int, quiet_rows: int) -> int:
    """End of the relaxation the window starts with: the first row from which the ratio stays
    near the level it settles to after it (the median of the `window` rows that follow), found
    as a fixed point (a decay drags a running base-line along; the level after it does not);
    0 when the window starts at that level."""
    end = 0
    for _ in range(64):
        after = logr[end:end + window]
        after = after[np.isfinite(after)]
        if after.size == 0:
            return end
        new = _episode_end(logr, float(np.median(after)) + margin, 0, quiet_rows)
        if new <= end:
            return end
        end = new
    return end


def _episodes(logr, base, sigma, prm: EventParams, window: int) -> list[tuple[str, int, int]]:
    """(kind, start, end) of the start transient and of every event; end is exclusive. An
    episode lasts until the ratio is back near the base-line from before it (a long decay
    drags a running base-line along, the level before the jump does not move)."""
    n = logr.size
    up = base + max(np.log10(prm.threshold), prm.noise_sigmas * sigma)
    margin = max(np.log10(prm.end_factor), 2.0 * sigma)
    out = []
    k = 0
    end = _transient_end(logr, margin, window, prm.quiet_rows)
    if end > 0:
        out.append(("transient", 0, end))
        k = end
    while k < n:
        if not logr[k] > up[k]:  # NaN rows never start an event
            k += 1
            continue
        start = k
        floor = out[-1][2] if out else 0
        while start > floor and logr[start - 1] > base[start - 1] + margin:
            start -= 1  # the rise belongs to the event
        end = max(_episode_end(logr, base[start] + margin, k, prm.quiet_rows), k + 1)
        out.append(("event", start, end))
        k = end
    return out


def _analyse(logr, strain, prm: EventParams):
    window = _rows(prm.baseline_strain, strain, 11)
    quiet = np.ones(logr.size, dtype=bool)
    episodes: list = []
    for _ in range(8):  # the quiet set and the base-line settle in a few rounds
        base = quiet_baseline(logr, quiet, window)
        sigma = _noise(logr, base, quiet)
        new = _episodes(logr, base, sigma, prm, window)
        mask = np.ones(logr.size, dtype=bool)
        for _, a, b in new:
            mask[a:b] = False
        if new == episodes and np.array_equal(mask, quiet):
            break
        episodes, quiet = new, mask
    return episodes, base, quiet, sigma


def _undershoot(row, logr, smooth, base, quiet, strain, stop, prm: EventParams, pre_rows):
    """Post-event minimum (smoothed) against the mean quiet base-line before the event."""
    a, peak = row["start"], row["peak"]
    pre = np.flatnonzero(quiet[max(0, a - pre_rows):a]) + max(0, a - pre_rows)
    pre = pre[np.isfinite(logr[pre])]
    pre_base = float(np.mean(logr[pre])) if pre.size else float(base[a])
    seg = slice(peak, stop)
    out = {"undershoot": False, "undershoot_depth": np.nan, "p_min": np.nan,
           "strain_min": np.nan, "strain_recovery": np.nan, "base": 10.0 ** pre_base}
    if stop - peak < 2:
        return out
    if not np.isfinite(smooth[seg]).any():
        return out
    k = peak + int(np.nanargmin(smooth[seg]))
    depth = 10.0 ** (smooth[k] - pre_base)
    out.update(undershoot_depth=depth, strain_min=float(strain[k]))
    noise = _noise(smooth, base, quiet)
    if depth < prm.undershoot_depth and smooth[k] < pre_base - 3.0 * noise \
            and k >= row["end"]:
        # a slow-down recovers towards the old base-line; a drop that stays is a new level.
        # Recovered: back to recovery_fraction of the base-line (strain_recovery); cut short
        # by the next episode or the window's end: climbed back at least half of the dip
        back = np.flatnonzero(smooth[k:stop] >= pre_base + np.log10(prm.recovery_fraction))
        tail = smooth[k:stop][np.isfinite(smooth[k:stop])]
        if back.size:
            out["undershoot"] = True
            out["strain_recovery"] = float(strain[k + back[0]] - strain[k])
        elif tail.size and tail[-1] - smooth[k] >= 0.5 * (pre_base - smooth[k]):
            out["undershoot"] = True
    return out


def detect_events(p, ratio, strain=None, params: EventParams | None = None) -> pd.DataFrame:
    """One row per episode of E_k/E_p (`ratio`) along the window: kind ('transient' for the
    start-of-window relaxation, 'event' otherwise), rows start/peak/end (end exclusive), p and
    strain there, the peak ratio, the pre-event base-line `base` and the jump peak/base,
    whether it decays back within the series (`complete`), and for events the undershoot
    (post-event minimum over base: `undershoot_depth`, where, and the strain to recover)."""
    prm = params or EventParams()
    p = np.asarray(p, dtype=float)
    ratio = np.asarray(ratio, dtype=float)
    strain = np.arange(p.size, dtype=float) if strain is None else np.asarray(strain, float)
    if ratio.size == 0:
        return pd.DataFrame(columns=EVENT_COLUMNS)
    logr = _log_ratio(ratio)
    episodes, base, quiet, _ = _analyse(logr, strain, prm)
    smooth = pd.Series(logr).rolling(prm.smooth_rows, center=True, min_periods=1).median()
    smooth = smooth.to_numpy()
    pre_rows = _rows(prm.pre_event_strain, strain, 5)
    rows = []
    for q, (kind, a, b) in enumerate(episodes):
        peak = a + int(np.nanargmax(logr[a:b]))
        last = min(b, logr.size - 1)
        row = {"kind": kind, "start": a, "peak": peak, "end": b, "p_start": p[a],
               "p_peak": p[peak], "p_end": p[last], "strain_start": strain[a],
               "strain_peak": strain[peak], "strain_end": strain[last],
               "ratio_peak": ratio[peak], "complete": b < logr.size}
        stop = episodes[q + 1][1] if q + 1 < len(episodes) else logr.size
        row.update(_undershoot(row, logr, smooth, base, quiet, strain, stop, prm, pre_rows))
        row["jump"] = row["ratio_peak"] / row["base"]
        if kind == "transient":
            row.update(undershoot=False, undershoot_depth=np.nan, p_min=np.nan,
                       strain_min=np.nan, strain_recovery=np.nan)
        elif row["undershoot"]:
            row["p_min"] = float(p[np.searchsorted(strain, row["strain_min"])])
        rows.append(row)
    return pd.DataFrame(rows, columns=EVENT_COLUMNS)


def event_summary(series: pd.DataFrame, events: pd.DataFrame) -> pd.DataFrame:
    """One row: events and undershoots counted, the transient's length, the share of quiet
    rows and the base-line E_k/E_p and E_k/E_a (medians over the quiet rows)."""
    quiet = np.ones(len(series), dtype=bool)
    for _, e in events.iterrows():
        quiet[int(e["start"]):int(e["end"])] = False
    ev = events[events["kind"] == "event"] if len(events) else events
    tr = events[events["kind"] == "transient"] if len(events) else events
    nan = np.full(len(series), np.nan)
    ek = series["ek"].to_numpy(float) if "ek" in series else nan
    ea = series["ea"].to_numpy(float) if "ea" in series else nan
    ratio = series["ek_ep"].to_numpy(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ek_ea = np.where(ea > 0, ek / ea, np.nan)
    pick = quiet & np.isfinite(ratio) & (ratio > 0)
    row = {"n_events": len(ev), "n_undershoots": int(ev["undershoot"].astype(bool).sum())
           if len(ev) else 0,
           "transient_rows": int(tr["end"].iloc[0]) if len(tr) else 0,
           "transient_end_strain": float(tr["strain_end"].iloc[0] - series["strain"].iloc[0])
           if len(tr) else 0.0,
           "quiet_fraction": float(quiet.mean()) if len(series) else np.nan,
           "baseline_ek_ep": float(np.median(ratio[pick])) if pick.any() else np.nan,
           "baseline_ek_ea": float(np.median(ek_ea[pick & np.isfinite(ek_ea)]))
           if (pick & np.isfinite(ek_ea)).any() else np.nan}
    return pd.DataFrame([row], columns=SUMMARY_COLUMNS)


def events_of_series(series: pd.DataFrame, params: EventParams | None = None) -> pd.DataFrame:
    """`detect_events` on a series table (p, strain, ek_ep columns)."""
    return detect_events(series["p"], series["ek_ep"], series["strain"], params)


def _largest_event(events: pd.DataFrame):
    """The row of the event with the largest jump (transients left out), or None."""
    ev = events[events["kind"] == "event"] if len(events) and "kind" in events else events
    return ev.loc[ev["jump"].astype(float).idxmax()] if len(ev) else None


def event_frames(frames: pd.DataFrame, events: pd.DataFrame) -> tuple[int, int] | None:
    """Frames (A, B) around the whole largest event: the last frame at or before its start and
    the first at or after its end (the decay included). Falls back on the frame pair with most
    lost contacts when there is no event table or no event."""
    e = _largest_event(events)
    if e is not None and len(frames) >= 2 and "step" in frames:
        strain = frames["strain"].to_numpy(float)
        a = int(np.searchsorted(strain, float(e["strain_start"]), side="right")) - 1
        b = int(np.searchsorted(strain, float(e["strain_end"]), side="left"))
        a, b = max(a, 0), min(b, len(frames) - 1)
        if b > a:
            return int(frames["frame"].iloc[a]), int(frames["frame"].iloc[b])
    return largest_event_frames(frames)


def peak_frame(frames: pd.DataFrame, events: pd.DataFrame) -> int | None:
    """The first frame at or after the peak of the largest event: with the frame before its
    start it brackets the rearrangement alone, before the decay recompresses the packing."""
    e = _largest_event(events)
    if e is None or len(frames) < 2 or "strain_peak" not in e:
        return None
    strain = frames["strain"].to_numpy(float)
    k = min(int(np.searchsorted(strain, float(e["strain_peak"]), side="left")), len(frames) - 1)
    return int(frames["frame"].iloc[k])


def largest_event_frames(frames: pd.DataFrame) -> tuple[int, int] | None:
    """Frames (a, b) around the largest event: the consecutive pair with most lost contacts."""
    if len(frames) < 2 or frames["lost"].max() <= 0:
        return None
    b = int(frames["lost"].to_numpy().argmax())
    if b == 0:
        return None
    return int(frames["frame"].iloc[b - 1]), int(frames["frame"].iloc[b])


def event_particles(run, frames: pd.DataFrame, events: pd.DataFrame | None = None
                    ) -> pd.DataFrame:
    """Positions and gained/lost flags of the particles from frame A before to frame B after
    the largest event (Fig. 5b), with the contacts gained and lost between A and B, and
    between A and the first frame after the event's peak (`frame_peak`: the rearrangement
    alone, `contacts_gained_rearrangement`, `contacts_lost_rearrangement`)."""
    from packings.analysis.contacts import contact_changes, particles_changing
    from packings.io import iter_frames

    cols = ["x", "y", "z", "d", "gained", "lost", "frame_a", "frame_b", "contacts_gained",
            "contacts_lost", "frame_peak", "contacts_gained_rearrangement",
            "contacts_lost_rearrangement"]
    events = events if events is not None else pd.DataFrame()
    pair = event_frames(frames, events)
    if pair is None:
        return pd.DataFrame(columns=cols)
    peak = peak_frame(frames, events)
    peak = peak if peak is not None and pair[0] < peak <= pair[1] else pair[1]
    wanted = sorted({pair[0], peak, pair[1]})
    got = dict(zip(wanted, iter_frames(run, wanted), strict=True))
    fa, fp, fb = got[pair[0]], got[peak], got[pair[1]]
    n = fa["x"].shape[0]
    ca, cp, cb = fa["contacts"], fp["contacts"], fb["contacts"]
    gain, lose = particles_changing(ca["i"], ca["j"], cb["i"], cb["j"], n)
    gained, lost = contact_changes(ca["i"], ca["j"], cb["i"], cb["j"], n)
    gained_r, lost_r = contact_changes(ca["i"], ca["j"], cp["i"], cp["j"], n)
    x = fb["x"]
    return pd.DataFrame({"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "d": fb["d"], "gained": gain,
                         "lost": lose, "frame_a": pair[0], "frame_b": pair[1],
                         "contacts_gained": gained, "contacts_lost": lost, "frame_peak": peak,
                         "contacts_gained_rearrangement": gained_r,
                         "contacts_lost_rearrangement": lost_r})[cols]


__all__ = ["EventParams", "detect_events", "events_of_series", "event_summary", "event_frames",
           "peak_frame", "event_particles", "quiet_baseline"]


def settling(series: pd.DataFrame, events: pd.DataFrame, factor: float = 2.0,
             smooth_rows: int = 11, at: float = 0.1) -> dict:
    """How a window starts: `settled_fraction`, the share of the window's strain before
    E_k/E_p (running median of `smooth_rows` rows) first comes within `factor` of the window's
    base-line (either side); `ratio_at`: that smoothed ratio over the base-line at the fraction
    `at` of the window (NaN when an event is under way there: `event_at`);
    `transient_fraction`, the detector's start transient as a share of the window's strain;
    `drift`: decades from the median log10 E_k/E_p of the quiet rows in the window's first half
    to that of its second half (a window in steady state drifts little; a decay from the
    loading rate drifts by its decades)."""
    strain = series["strain"].to_numpy(float)
    ratio = series["ek_ep"].to_numpy(float)
    nan = {"settled_fraction": np.nan, "ratio_at": np.nan, "transient_fraction": np.nan,
           "event_at": False, "drift": np.nan}
    if strain.size < 2 or not strain[-1] > strain[0]:
        return nan
    base = float(event_summary(series, events)["baseline_ek_ep"].iloc[0])
    if not (np.isfinite(base) and base > 0):
        return nan
    span = strain[-1] - strain[0]
    smooth = pd.Series(_log_ratio(ratio)).rolling(smooth_rows, center=True,
                                                  min_periods=1).median().to_numpy()
    near = np.flatnonzero(np.abs(smooth - np.log10(base)) <= np.log10(factor))
    settled = int(near[0]) if near.size else strain.size - 1
    k_at = min(int(np.searchsorted(strain, strain[0] + at * span)), strain.size - 1)
    tr = events[events["kind"] == "transient"] if len(events) else events
    ev = events[events["kind"] == "event"] if len(events) else events
    event_at = bool(((ev["start"] <= k_at) & (k_at < ev["end"])).any()) if len(ev) else False
    quiet = np.isfinite(smooth)
    for _, e in ev.iterrows():
        quiet[int(e["start"]):int(e["end"])] = False
    logr = _log_ratio(ratio)
    half = strain < strain[0] + 0.5 * span
    first, second = logr[quiet & half], logr[quiet & ~half]
    drift = float(np.nanmedian(second) - np.nanmedian(first)) \
        if np.isfinite(first).any() and np.isfinite(second).any() else np.nan
    return {"settled_fraction": float((strain[settled] - strain[0]) / span),
            "ratio_at": np.nan if event_at else float(10.0 ** smooth[k_at] / base),
            "event_at": event_at, "drift": drift,
            "transient_fraction": float((tr["strain_end"].iloc[0] - strain[0]) / span)
            if len(tr) else 0.0}
