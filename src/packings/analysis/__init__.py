"""Analysis of DEM runs: per-frame tables, contact changes, events, jamming point, window
averages. Pure functions on arrays and DataFrames; reading run files is done by the callers."""

from packings.analysis.contacts import contact_changes, particles_changing
from packings.analysis.events import EventParams, detect_events, event_summary, events_of_series
from packings.analysis.jamming import jamming_fraction
from packings.analysis.window import window_averages

__all__ = ["contact_changes", "particles_changing", "detect_events", "EventParams",
           "event_summary", "events_of_series", "jamming_fraction",
           "window_averages"]
