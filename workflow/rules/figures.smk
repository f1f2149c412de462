# One rule (and one target) per artefact of the paper: `snakemake --cores 2 fig07`.
import math


def _runs(kind, mus, rates=(ZOOM_RATE,), what="series"):
    have = [m for m in MUS if any(math.isclose(float(m), float(x)) for x in mus)]
    if kind == "load":
        return [f"{RESULTS}/analysis/load_mu{m}_{what}.csv" for m in have]
    return [
        f"{RESULTS}/analysis/zoom_mu{m}_rate{r}_{what}.csv"
        for m in have
        for r in rates
        if (m, r) in ZOOM_RUNS
    ]


ALL_MU = [float(m) for m in MUS]
HAS_MU01 = any(math.isclose(m, 0.1) for m in ALL_MU)
MU01_RATES = [r for m, r in ZOOM_RUNS if math.isclose(float(m), 0.1)]
WINDOW = [f"{RESULTS}/analysis/window_averages.csv"]

FIGURES = {
    "fig01": {},
    "fig02": {"load_series": _runs("load", ALL_MU)},
    "fig03": {"load_measures": _runs("load", ALL_MU, what="measures")},
    "fig04": {"zoom_series": _runs("zoom", ALL_MU)},
    "fig05": {
        "zoom_frames": _runs("zoom", [0.1], what="frames"),
        "zoom_series": _runs("zoom", [0.1]),
        "event_particles": [f"{RESULTS}/analysis/event_particles.csv"] if HAS_MU01 else [],
    },
    "fig06": {"zoom_series": _runs("zoom", [0.1], rates=MU01_RATES)},
    "fig07": {
        "zoom_series": _runs("zoom", [1e-4, 0.1, 1.0]),
        "zoom_frames": _runs("zoom", [1e-4, 0.1, 1.0], what="frames"),
    },
    "fig08": {"zoom_distances": _runs("zoom", ALL_MU, what="distances")},
    "fig09": {
        "zoom_distances": _runs("zoom", [1e-4, 0.1], what="distances"),
        "zoom_series": _runs("zoom", [1e-4, 0.1]),
    },
    "fig10": {"window": WINDOW},
    "fig11": {"window": WINDOW},
    "fig12": {"window": WINDOW},
    "fig13": {"load_measures": _runs("load", ALL_MU, what="measures")},
    "fig14": {"window": WINDOW},
    "fig15": {"window": WINDOW},
    "fig16": {"window": WINDOW},
    "fig17": {"window": WINDOW},
    "fig18": {"window": WINDOW},
}
ARTEFACTS = [f"{RESULTS}/figures/{name}.pdf" for name in FIGURES] + [
    f"{RESULTS}/figures/{name}.png" for name in FIGURES
]


for _name, _inputs in FIGURES.items():

    rule:
        name:
            _name
        input:
            **_inputs,
        output:
            pdf=report(
                f"{RESULTS}/figures/{_name}.pdf",
                caption=f"../report/{_name}.rst",
                category="Figures",
            ),
            png=f"{RESULTS}/figures/{_name}.png",
        log:
            f"{RESULTS}/logs/{_name}.log",
        localrule: True
        params:
            name=_name,
            config=config,
        script:
            "../scripts/figure.py"


rule table1:
    """Table 1 (Markdown and CSV) side by side with the paper's values."""
    input:
        table1=f"{RESULTS}/analysis/table1.csv",
    output:
        md=report(f"{RESULTS}/tables/table1.md", caption="../report/table1.rst", category="Tables"),
        csv=f"{RESULTS}/tables/table1.csv",
    log:
        f"{RESULTS}/logs/table1.log",
    localrule: True
    params:
        name="table1",
        config=config,
    script:
        "../scripts/figure.py"


ARTEFACTS += [f"{RESULTS}/tables/table1.md", f"{RESULTS}/tables/table1.csv"]
