"""Figures and Table 1 of Taghizadeh, Luding, Basak & Kondic, Soft Matter 2024, 20, 6440.

One function per artefact (``fig01`` ... ``fig18``, ``table1``), each reading the tidy CSVs
written by the analysis rules and writing a PDF and a PNG (Table 1: Markdown + CSV).  Every
function draws whatever mu / rates are present and leaves a short note on the axes where data
are missing or empty ("no events in this window", "mu = 0: no tangential network").

Snakemake scripts call the dispatcher::

    make(name, inputs, outputs, config)

``name``: one of :data:`FIGURES`; ``outputs``: ``[pdf, png]`` (Table 1: ``[md, csv]``; the
format of each output follows its suffix); ``config``: the validated workflow preset (keys
read: ``loading.p_z``, ``loading.strain_rate``, ``zoom.dp``, ``zoom.strain_rate``,
``zoom.extra_rates``, ``mu``, ``preset``); ``inputs`` maps keys to a path or a list of paths.
The mu and rate of each file come from its name (``mu([^_]+)``, ``rate([^_]+)``).

Input keys (files under ``results/<preset>/analysis/``):

=================  ==========================================
key                files
=================  ==========================================
load_series        ``load_mu{mu}_series.csv``
load_measures      ``load_mu{mu}_measures.csv``
zoom_series        ``zoom_mu{mu}_rate{rate}_series.csv``
zoom_frames        ``zoom_mu{mu}_rate{rate}_frames.csv``
zoom_distances     ``zoom_mu{mu}_rate{rate}_distances.csv``
zoom_events        ``zoom_mu{mu}_rate{rate}_events.csv``
window             ``window_averages.csv``
table1             ``table1.csv``
event_particles    ``event_particles.csv``
=================  ==========================================

Keys per artefact (``needs``: required keys, an empty list of files is fine; ``optional``:
used when given):

=======  ==================================  ============  ===============================
name     needs                               optional      content
=======  ==================================  ============  ===============================
table1   table1                                            Table 1, ours vs paper (md, csv)
fig01    (none)                                            toy networks, beta0 PDs, W2
fig02    load_series                                       p, log p, E_k/E_p, C vs phi
fig03    load_measures                                     TP0_n, TP0_t of forces vs phi
fig04    zoom_series                         zoom_events   E_k/E_p (E_a/E_p dashed) vs p
fig05    zoom_frames, event_particles        zoom_series   GC/LC + E_k/E_p; 3D event view
fig06    zoom_series                                       E_k/E_p vs p (mu = 0.1, all rates);
                                                           base-line vs rate, fitted slope
fig07    zoom_series                                       P_slide (log) vs p, mu = 1e-4, 0.1, 1
fig08    zoom_distances                                    W2 beta0/1 x normal/tangential
fig09    zoom_distances, zoom_series                       W2 beta0_t and E_k/E_p vs p
fig10    window                                            F_n, F_t/mu vs mu
fig11    window                                            W2b0_n, W2b1_n (+ sigma)
fig12    window                                            W2b0_t, W2b1_t (+ sigma)
fig13    load_measures                                     TP1_n, TP1_t of forces vs phi
fig14    window                                            TP0_n, TP1_n vs mu
fig15    window                                            TP0_t, TP1_t vs mu
fig16    window                                            NG0_n, NG1_n, NG0_t, NG1_t
fig17    window                                            L0_n, L1_n vs mu
fig18    window                                            L0_t, L1_t vs mu
=======  ==================================  ============  ===============================

Zoom figures use the base zoom rate ``zoom.strain_rate`` (fig06: every rate of mu = 0.1).
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Mapping, Sequence

# The one registry of the artefacts: the function that draws each (module.function, imported
# only when drawn, so that reading the registry costs no plotting library), the input keys it
# reads, and which runs' files those are: `mu` (None: every mu of the preset) and `rates`
# ("zoom": the base zoom rate; "every": every zoom rate of those mu). The workflow's figure
# rules (`packings.workflow.figure_inputs`) and the cost of a target (`workflow.notes`) read it.
FIGURES: dict[str, dict] = {
    "table1": {"func": "table.table1", "needs": ["table1"], "formats": ("md", "csv")},
    "fig01": {"func": "topo.fig01", "needs": []},
    "fig02": {"func": "classical.fig02", "needs": ["load_series"]},
    "fig03": {"func": "topo.fig03", "needs": ["load_measures"]},
    "fig04": {"func": "classical.fig04", "needs": ["zoom_series"], "optional": ["zoom_events"]},
    "fig05": {"func": "classical.fig05", "needs": ["zoom_frames", "event_particles"],
              "optional": ["zoom_series"], "mu": (0.1,)},
    "fig06": {"func": "classical.fig06", "needs": ["zoom_series"], "mu": (0.1,),
              "rates": "every"},
    "fig07": {"func": "classical.fig07", "needs": ["zoom_series"], "mu": (1e-4, 0.1, 1.0)},
    "fig08": {"func": "topo.fig08", "needs": ["zoom_distances"]},
    "fig09": {"func": "topo.fig09", "needs": ["zoom_distances", "zoom_series"],
              "mu": (1e-4, 0.1)},
    "fig10": {"func": "averages.fig10", "needs": ["window"]},
    "fig11": {"func": "averages.fig11", "needs": ["window"]},
    "fig12": {"func": "averages.fig12", "needs": ["window"]},
    "fig13": {"func": "topo.fig13", "needs": ["load_measures"]},
    "fig14": {"func": "averages.fig14", "needs": ["window"]},
    "fig15": {"func": "averages.fig15", "needs": ["window"]},
    "fig16": {"func": "averages.fig16", "needs": ["window"]},
    "fig17": {"func": "averages.fig17", "needs": ["window"]},
    "fig18": {"func": "averages.fig18", "needs": ["window"]},
}
for _spec in FIGURES.values():
    _spec.setdefault("optional", [])
    _spec.setdefault("formats", ("pdf", "png"))
    _spec.setdefault("mu", None)
    _spec.setdefault("rates", "zoom")

INPUT_KEYS = ("load_series", "load_measures", "zoom_series", "zoom_frames", "zoom_distances",
              "zoom_events", "window", "table1", "event_particles")


def inputs_of(name: str) -> list[str]:
    """The input keys artefact `name` reads (required, then optional)."""
    spec = FIGURES[name]
    return [*spec["needs"], *spec["optional"]]


def _function(name: str):
    module, func = FIGURES[name]["func"].split(".")
    return getattr(importlib.import_module(f"packings.figures.{module}"), func)


def __getattr__(attr: str):  # the toy example of Fig. 1, without importing it up front
    if attr in ("toy_example", "toy_annotation"):
        from packings.figures import topo

        return getattr(topo, attr)
    raise AttributeError(f"module 'packings.figures' has no attribute {attr!r}")


def _paths(v) -> list[str]:
    if v is None:
        return []
    if isinstance(v, str):
        return [v]
    return [str(x) for x in v]


def make(name: str, inputs: Mapping[str, Sequence[str] | str] | None, outputs: Sequence[str],
         config: Mapping | None = None) -> None:
    """Build artefact `name` from `inputs` (key -> path(s)) into `outputs`.

    Raises KeyError for an unknown name.  A required key that is missing (warning) or maps to
    no files, and files that are empty, are drawn as "no data" with a note on the axes; keys
    an artefact does not use are ignored."""
    if name not in FIGURES:
        raise KeyError(f"unknown figure {name!r}; known: {', '.join(FIGURES)}")
    spec = FIGURES[name]
    inputs = dict(inputs or {})
    missing = [k for k in spec["needs"] if k not in inputs]
    if missing:  # drawn as "no data" (Snakemake may drop an empty named input)
        warnings.warn(f"{name}: no input key(s) {missing} (needs {spec['needs']}); drawing "
                      "without them", stacklevel=2)
    outputs = [str(o) for o in ([outputs] if isinstance(outputs, str) else outputs)]
    if not outputs:
        raise ValueError(f"{name}: no outputs given")
    func = _function(name)
    args = [_paths(inputs.get(k)) for k in spec["needs"]]
    kwargs = {k: _paths(inputs[k]) for k in spec["optional"] if k in inputs}
    func(*args, outputs, config or {}, **kwargs)


__all__ = ["FIGURES", "INPUT_KEYS", "inputs_of", "make", "toy_example", "toy_annotation"]
