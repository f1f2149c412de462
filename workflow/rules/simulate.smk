# DEM stages: the common frictionless packing, one loading branch per mu, zoom windows.


rule initial:
    """One random frictionless packing at phi0; every mu starts from it (paper Sec. 3.1)."""
    output:
        run=protected(f"{RESULTS}/sim/initial.h5"),
        scene=f"{RESULTS}/sim/initial.yaml",
    log:
        f"{RESULTS}/logs/initial.log",
    benchmark:
        f"{RESULTS}/benchmarks/initial.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=cost.job_minutes(config, "initial"),
    retries: cost.job_retries(config, "initial", in_cluster_job=workflow.remote_exec)
    params:
        kind="initial",
        config=wf.rule_config(config, "initial"),
    script:
        "../scripts/simulate.py"


rule load:
    """Isotropic compression at the loading rate from phi0 through p_z (exact frame) to
    phi_max."""
    input:
        run=f"{RESULTS}/sim/initial.h5",
    output:
        run=protected(f"{RESULTS}/sim/load_mu{{mu}}.h5"),
        scene=f"{RESULTS}/sim/load_mu{{mu}}.yaml",
    log:
        f"{RESULTS}/logs/load_mu{{mu}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/load_mu{{mu}}.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=lambda wc: cost.job_minutes(config, "load", wc),
    retries: cost.job_retries(config, "load", in_cluster_job=workflow.remote_exec)
    params:
        kind="load",
        config=wf.rule_config(config, "load"),
    script:
        "../scripts/simulate.py"


rule zoom:
    """Restart at the exact p_z state and compress slowly to p_z + dp with dense frames."""
    input:
        run=f"{RESULTS}/sim/load_mu{{mu}}.h5",
    output:
        run=protected(f"{RESULTS}/sim/zoom_mu{{mu}}_rate{{rate}}.h5"),
        scene=f"{RESULTS}/sim/zoom_mu{{mu}}_rate{{rate}}.yaml",
    log:
        f"{RESULTS}/logs/zoom_mu{{mu}}_rate{{rate}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/zoom_mu{{mu}}_rate{{rate}}.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=lambda wc: cost.job_minutes(config, "zoom", wc),
    retries: cost.job_retries(config, "zoom", in_cluster_job=workflow.remote_exec)
    params:
        kind="zoom",
        config=wf.rule_config(config, "zoom"),
    script:
        "../scripts/simulate.py"
