# Rules shared by every stage.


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
