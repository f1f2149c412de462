# What accuracy costs in time: `snakemake --cores 2 accuracy` (not part of `all`).

ACC = f"{RESULTS}/accuracy"
KNOBS = [
    "time_step",
    "loading_rate",
    "system_size",
    "output_interval",
    "distance_tolerance",
    "preparation",
]
# the knobs that need a zoom window use the first realisation's
FIRST = wf.realisation_dir(RESULTS, SEEDS[0])
ZOOM01 = f"{FIRST}/sim/zoom_mu0.1_rate{ZOOM_RATE}.h5"


rule accuracy_knob:
    """Error and cost of one fidelity knob (small simulations or the mu = 0.1 zoom run); the
    preparation knob: phi_j, phi(p_z), C(p_z), E_k/E_p(p_z) against Table 1 for each choice of
    the common start."""
    input:
        zoom=lambda wc: [ZOOM01] if wc.knob in ("output_interval", "distance_tolerance") else [],
    output:
        f"{ACC}/{{knob}}.csv",
    log:
        f"{RESULTS}/logs/accuracy_{{knob}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/accuracy_{{knob}}.tsv"
    wildcard_constraints:
        knob="|".join(KNOBS),
    threads: 1
    resources:
        runtime=cost.capped_minutes(config, 30),
    params:
        config=wf.rule_config(config, "accuracy"),
    script:
        "../scripts/accuracy.py"


rule accuracy_cost_model:
    """Predicted (cost model) against measured wall and CPU time of the preset's DEM rules."""
    input:
        f"{FIRST}/analysis/table1.csv",
    output:
        f"{ACC}/cost_model.csv",
    log:
        f"{RESULTS}/logs/accuracy_cost_model.log",
    localrule: True
    params:
        config=wf.rule_config(config, "accuracy"),
        benchmarks=f"{FIRST}/benchmarks",
    script:
        "../scripts/accuracy.py"


rule accuracy:
    """The accuracy-cost table and its error-versus-cost figure."""
    input:
        knobs=expand(f"{ACC}/{{knob}}.csv", knob=KNOBS),
        cost=f"{ACC}/cost_model.csv",
    output:
        table=f"{ACC}/accuracy.csv",
        pdf=report(f"{RESULTS}/figures/accuracy.pdf", caption="../report/accuracy.rst",
                   category="Accuracy and cost"),
        png=f"{RESULTS}/figures/accuracy.png",
    log:
        f"{RESULTS}/logs/accuracy.log",
    localrule: True
    params:
        config=wf.rule_config(config, "accuracy"),
    script:
        "../scripts/accuracy.py"
