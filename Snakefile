# Reproduction of Taghizadeh, Luding, Basak & Kondic, Soft Matter 2024, 20, 6440.
# Run:  snakemake --cores 2                      (default preset, config.yaml)
#       snakemake --cores 2 --configfile workflow/presets/smoke.yaml
from snakemake.utils import min_version, validate

min_version("9.19")


configfile: "config.yaml"


# One-line message naming the offending key before Snakemake's own (verbose) validation,
# which then fills in the schema's defaults.
from packings.config import ConfigError, validate as check_config
from packings.workflow.preset import normalise_command_line

normalise_command_line(config)
try:
    check_config(config, "workflow/schemas/config.schema.yaml")
except ConfigError as err:
    raise WorkflowError(str(err)) from None
validate(config, "workflow/schemas/config.schema.yaml")

RESULTS = f"results/{config['preset']}"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/topology.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/claims.smk"
include: "workflow/rules/accuracy.smk"
include: "workflow/rules/pilot.smk"


report: "workflow/report/workflow.rst"


rule all:
    """Every artefact of the preset: Table 1, Figs 1-18 and the claims table."""
    input:
        f"{RESULTS}/config.resolved.yaml",
        ARTEFACTS,
        CLAIMS_OUT,
    default_target: True
