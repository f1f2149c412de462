# Shared definitions: labels, run lists, resources.
from packings.workflow import cost
import packings.workflow as wf

SEEDS = wf.seeds(config)
MUS = wf.mu_labels(config)
ZOOM_RATE = wf.label(config["zoom"]["strain_rate"])
ZOOM_RUNS = wf.zoom_runs(config)
# each realisation's zoom runs (extra seeds may run the zoom rate only: extra_seeds)
SEED_ZOOM_RUNS = [
    (s, m, r) for s, runs in wf.seed_zoom_runs(config).items() for m, r in runs
]
THREADS = int(config["threads"])
N_PARTICLES = int(config["particles"]["count"])
SIM_MEM_MB = wf.sim_mem_mb(N_PARTICLES)
# one realisation's runs, topology, tables, logs and benchmarks: results/<preset>/seed<S>/
REAL = f"{RESULTS}/seed{{seed}}"


wildcard_constraints:
    seed=r"[0-9]+",
    mu=r"[0-9.e+-]+",
    rate=r"[0-9.e+-]+",


rule resolved_config:
    """The validated preset with every default filled in: what this run actually used."""
    output:
        f"{RESULTS}/config.resolved.yaml",
    log:
        f"{RESULTS}/logs/resolved_config.log",
    localrule: True
    params:
        config=config,
    script:
        "../scripts/resolved_config.py"
