# DEM stages of each realisation (seed): the common frictionless packing, one loading branch
# per mu, zoom windows.


rule initial:
    """One random frictionless packing at phi0; every mu starts from it (paper Sec. 3.1)."""
    output:
        run=protected(f"{REAL}/sim/initial.h5"),
        scene=f"{REAL}/sim/initial.yaml",
    log:
        f"{REAL}/logs/initial.log",
    benchmark:
        f"{REAL}/benchmarks/initial.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=cost.job_minutes(config, "initial"),
    retries: cost.job_retries(config, "initial", in_cluster_job=workflow.remote_exec)
    params:
        kind="initial",
        config=lambda wc: wf.rule_config(config, "initial", wc.seed),
    script:
        "../scripts/simulate.py"


rule load:
    """Isotropic compression at the loading rate from phi0 through p_z (exact frame) to
    phi_max."""
    input:
        run=f"{REAL}/sim/initial.h5",
    output:
        run=protected(f"{REAL}/sim/load_mu{{mu}}.h5"),
        scene=f"{REAL}/sim/load_mu{{mu}}.yaml",
    log:
        f"{REAL}/logs/load_mu{{mu}}.log",
    benchmark:
        f"{REAL}/benchmarks/load_mu{{mu}}.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=lambda wc: cost.job_minutes(config, "load", wc),
    retries: cost.job_retries(config, "load", in_cluster_job=workflow.remote_exec)
    params:
        kind="load",
        config=lambda wc: wf.rule_config(config, "load", wc.seed),
    script:
        "../scripts/simulate.py"


rule zoom:
    """Restart at the exact p_z state and compress slowly to p_z + dp with dense frames."""
    input:
        run=f"{REAL}/sim/load_mu{{mu}}.h5",
    output:
        run=protected(f"{REAL}/sim/zoom_mu{{mu}}_rate{{rate}}.h5"),
        scene=f"{REAL}/sim/zoom_mu{{mu}}_rate{{rate}}.yaml",
    log:
        f"{REAL}/logs/zoom_mu{{mu}}_rate{{rate}}.log",
    benchmark:
        f"{REAL}/benchmarks/zoom_mu{{mu}}_rate{{rate}}.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=lambda wc: cost.job_minutes(config, "zoom", wc),
    retries: cost.job_retries(config, "zoom", in_cluster_job=workflow.remote_exec)
    params:
        kind="zoom",
        config=lambda wc: wf.rule_config(config, "zoom", wc.seed),
    script:
        "../scripts/simulate.py"
