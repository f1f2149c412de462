# Persistence diagrams of every frame, their measures and consecutive-frame distances.


rule topology_zoom:
    """Diagrams (HDF5), measures and W2/bottleneck distances of a zoom run."""
    input:
        run=f"{REAL}/sim/zoom_mu{{mu}}_rate{{rate}}.h5",
    output:
        diagrams=f"{REAL}/topology/zoom_mu{{mu}}_rate{{rate}}_diagrams.h5",
        measures=f"{REAL}/analysis/zoom_mu{{mu}}_rate{{rate}}_measures.csv",
        distances=f"{REAL}/analysis/zoom_mu{{mu}}_rate{{rate}}_distances.csv",
    log:
        f"{REAL}/logs/topology_zoom_mu{{mu}}_rate{{rate}}.log",
    benchmark:
        f"{REAL}/benchmarks/topology_zoom_mu{{mu}}_rate{{rate}}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=lambda wc: cost.job_minutes(config, "topology_zoom", wc),
    params:
        kind="zoom",
        config=wf.rule_config(config, "topology"),
    script:
        "../scripts/topology.py"


rule topology_load:
    """Measures (TP, N_G, lifespans) of the loading-branch frames (Figs 3, 13)."""
    input:
        run=f"{REAL}/sim/load_mu{{mu}}.h5",
    output:
        measures=f"{REAL}/analysis/load_mu{{mu}}_measures.csv",
    log:
        f"{REAL}/logs/topology_load_mu{{mu}}.log",
    benchmark:
        f"{REAL}/benchmarks/topology_load_mu{{mu}}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=lambda wc: cost.job_minutes(config, "topology_load", wc),
    params:
        kind="load",
        config=wf.rule_config(config, "topology"),
    script:
        "../scripts/topology.py"
