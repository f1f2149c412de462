"""Snakemake wrapper for the analysis rules (logic in packings.analysis)."""

import sys

import pandas as pd

from packings.analysis import EventParams, event_summary, events_of_series, window_averages
from packings.analysis.ensemble import event_counts, table1_ensemble, window_ensemble
from packings.analysis.events import event_particles
from packings.analysis.runs import frame_table, series_table
from packings.analysis.tables import coordination_of_touching, table1
from packings.io import read_frame
from packings.workflow import pz_frame

sm = snakemake  # noqa: F821
kind = sm.params.kind
with open(sm.log[0], "w") as log:
    sys.stderr = log
    if kind == "series":
        series_table(sm.input.run).to_csv(sm.output[0], index=False)
    elif kind == "frames":
        frames = frame_table(sm.input.run)
        frames.to_csv(sm.output.frames, index=False)
        series = series_table(sm.input.run)
        events = events_of_series(series, EventParams.from_config(sm.params.events))
        events.to_csv(sm.output.events, index=False)
        event_summary(series, events).to_csv(sm.output.summary, index=False)
    elif kind == "window":
        parts = []
        for mu, f, m, d in zip(sm.params.mus, sm.input.frames, sm.input.measures,
                               sm.input.distances, strict=True):
            frames = pd.read_csv(f)
            c_z = float(frames["c"].iloc[0])
            measures = pd.read_csv(m)
            distances = pd.read_csv(d)
            parts.append(window_averages(frames, measures, distances, float(mu), c_z, sm.params.n))
        pd.concat(parts).to_csv(sm.output[0], index=False)
    elif kind == "table1":
        series = {float(mu): pd.read_csv(p) for mu, p in zip(sm.params.mus, sm.input.series,
                                                              strict=True)}
        touching = {}
        for mu, run in zip(sm.params.mus, sm.input.runs, strict=True):
            con = read_frame(run, pz_frame(run))["contacts"]
            touching[float(mu)] = coordination_of_touching(con["i"], con["j"],
                                                           int(sm.params.n))
        table1(series, float(sm.params.loading_rate), c_touching=touching).to_csv(
            sm.output[0], index=False)
    elif kind == "window_ensemble":
        window_ensemble({s: pd.read_csv(p) for s, p in zip(sm.params.seeds, sm.input,
                                                            strict=True)}).to_csv(
            sm.output[0], index=False)
    elif kind == "table1_ensemble":
        table1_ensemble({s: pd.read_csv(p) for s, p in zip(sm.params.seeds, sm.input,
                                                           strict=True)}).to_csv(
            sm.output[0], index=False)
    elif kind == "event_counts":
        keys = [tuple(k) for k in sm.params.runs]
        summaries = {k: pd.read_csv(p) for k, p in zip(keys, sm.input.summaries, strict=True)}
        rows = {k: len(pd.read_csv(p, usecols=["strain"]))
                for k, p in zip(keys, sm.input.series, strict=True)}
        event_counts(summaries, rows).to_csv(sm.output[0], index=False)
    elif kind == "event_particles":
        event_particles(sm.input.run, pd.read_csv(sm.input.frames),
                        pd.read_csv(sm.input.events)).to_csv(sm.output[0], index=False)
    print(f"{kind}: wrote {list(sm.output)}", file=log)
