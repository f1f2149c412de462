"""Events: jumps of E_k/E_p above its base-line (paper Sec. 4.2)."""

from __future__ import annotations

import numpy as np
import pandas as pd


def baseline(ratio: np.ndarray, window: int | None = None) -> np.ndarray:
    """Running median of log10(E_k/E_p): the smooth base-line between events. The default
    window (a fifth of the data, at least 101 rows) is wide enough that an event and its
    undershoot do not drag the median."""
    if window is None:
        window = max(101, len(ratio) // 5)
    logr = np.log10(np.maximum(np.asarray(ratio, dtype=float), 1e-300))
    s = pd.Series(logr).rolling(window, center=True, min_periods=1).median()
    return 10.0 ** s.to_numpy()


def detect_events(p, ratio, threshold: float = 10.0, window: int | None = None) -> pd.DataFrame:
    """Events are maximal runs where E_k/E_p exceeds `threshold` x its base-line.

    Returns one row per event: index of the peak, p at the peak, peak ratio, peak/base-line,
    and whether an undershoot (ratio below base-line / 2) follows before the next event.
    """
    ratio = np.asarray(ratio, dtype=float)
    p = np.asarray(p, dtype=float)
    if ratio.size == 0:
        return pd.DataFrame(columns=["start", "peak", "end", "p_peak", "ratio_peak",
                                     "jump", "undershoot"])
    base = baseline(ratio, window)
    above = ratio > threshold * base
    rows = []
    k = 0
    n = ratio.size
    while k < n:
        if not above[k]:
            k += 1
            continue
        start = k
        while k < n and above[k]:
            k += 1
        end = k
        peak = start + int(np.argmax(ratio[start:end]))
        rows.append({"start": start, "peak": peak, "end": end, "p_peak": p[peak],
                     "ratio_peak": ratio[peak], "jump": ratio[peak] / base[peak]})
    for q, row in enumerate(rows):
        stop = rows[q + 1]["start"] if q + 1 < len(rows) else n
        seg = slice(row["end"], stop)
        row["undershoot"] = bool(np.any(ratio[seg] < 0.5 * base[seg])) if stop > row["end"] \
            else False
    return pd.DataFrame(rows, columns=["start", "peak", "end", "p_peak", "ratio_peak", "jump",
                                       "undershoot"])


def largest_event_frames(frames: pd.DataFrame) -> tuple[int, int] | None:
    """Frames (a, b) around the largest event: the consecutive pair with most lost contacts."""
    if len(frames) < 2 or frames["lost"].max() <= 0:
        return None
    b = int(frames["lost"].to_numpy().argmax())
    if b == 0:
        return None
    return int(frames["frame"].iloc[b - 1]), int(frames["frame"].iloc[b])


def event_particles(run, frames: pd.DataFrame) -> pd.DataFrame:
    """Positions and gained/lost flags of the particles across the largest event (Fig. 5b)."""
    from packings.analysis.contacts import particles_changing
    from packings.io import iter_frames

    cols = ["x", "y", "z", "d", "gained", "lost", "frame_a", "frame_b"]
    pair = largest_event_frames(frames)
    if pair is None:
        return pd.DataFrame(columns=cols)
    fa, fb = iter_frames(run, pair)
    n = fa["x"].shape[0]
    ca, cb = fa["contacts"], fb["contacts"]
    gain, lose = particles_changing(ca["i"], ca["j"], cb["i"], cb["j"], n)
    x = fb["x"]
    return pd.DataFrame({"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "d": fb["d"], "gained": gain,
                         "lost": lose, "frame_a": pair[0], "frame_b": pair[1]})
