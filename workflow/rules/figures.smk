# One rule (and one target) per artefact of the paper: `snakemake --cores 2 fig07`.
FIGURES = wf.figure_inputs(config, RESULTS)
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
            config=wf.rule_config(config, "figure"),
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
        config=wf.rule_config(config, "figure"),
    script:
        "../scripts/figure.py"


ARTEFACTS += [f"{RESULTS}/tables/table1.md", f"{RESULTS}/tables/table1.csv",
              f"{RESULTS}/analysis/event_counts.csv"]
