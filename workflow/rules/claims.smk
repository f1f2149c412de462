# Which findings of the paper this run reproduces: `snakemake --cores 2 claims`.
from packings.analysis import claims as claims_lib

CLAIM_FIGURES = [name for name in FIGURES if claims_lib.claim_ids(name)] + ["table1"]
CLAIM_KEYS = ("preset", "seed", "threads", "particles", "material", "contact", "background",
              "time_step", "preparation", "mu", "loading", "zoom", "events", "extra_seeds")


rule claims:
    """The claims table: one row per checkable statement of the paper's Sections 3-5 and
    appendices, with this run's value and verdict; one caption fragment per figure."""
    input:
        **claims_lib.input_paths(config, RESULTS),
    output:
        csv=f"{RESULTS}/claims/claims.csv",
        md=report(f"{RESULTS}/claims/claims.md", caption="../report/claims.rst",
                  category="Claims"),
        captions=expand(f"{RESULTS}/claims/captions/{{name}}.rst", name=CLAIM_FIGURES),
    log:
        f"{RESULTS}/logs/claims.log",
    localrule: True
    params:
        config={**{k: config[k] for k in CLAIM_KEYS if k in config}, "seeds": SEEDS},
        paper_preset="workflow/presets/paper.yaml",
    script:
        "../scripts/claims.py"


CLAIMS_OUT = [f"{RESULTS}/claims/claims.csv", f"{RESULTS}/claims/claims.md"]
