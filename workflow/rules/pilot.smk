# The pilot: every kind of DEM rule of the preset for a short budget on this machine (or a node):
# `snakemake --cores 2 pilot --configfile PRESET`. `packings estimate` and the rules' runtime
# requests then use its speeds (packings.workflow.pilot).


rule pilot:
    """Speed and memory of each DEM rule kind of the preset, and its predicted cost."""
    output:
        csv=f"{RESULTS}/pilot/pilot.csv",
        json=f"{RESULTS}/pilot/pilot.json",
    log:
        f"{RESULTS}/logs/pilot.log",
    benchmark:
        f"{RESULTS}/benchmarks/pilot.tsv"
    threads: THREADS
    resources:
        mem_mb=SIM_MEM_MB,
        runtime=cost.capped_minutes(config, 30),
    params:
        config=config,
    script:
        "../scripts/pilot.py"
