"""Analysis of DEM runs: per-frame tables, contact changes, events, jamming point, window
averages. Pure functions on arrays and DataFrames; reading run files is done by the callers.

The names below are loaded on first use (PEP 562): a topology rule that needs only
`packings.analysis.runs` does not pay for SciPy's statistics (about 1.3 s of CPU)."""

from __future__ import annotations

import importlib

_HOMES = {
    "contact_changes": "contacts", "particles_changing": "contacts",
    "detect_events": "events", "EventParams": "events", "event_summary": "events",
    "events_of_series": "events", "jamming_fraction": "jamming",
    "window_averages": "window",
}

__all__ = ["contact_changes", "particles_changing", "detect_events", "EventParams",
           "event_summary", "events_of_series", "jamming_fraction",
           "window_averages"]


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'packings.analysis' has no attribute {name!r}")
    return getattr(importlib.import_module(f"packings.analysis.{home}"), name)


def __dir__():
    return sorted(set(globals()) | set(__all__))
