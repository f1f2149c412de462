"""Write the validated configuration (defaults filled) next to the results."""

import sys

import yaml

with open(snakemake.log[0], "w") as log:  # noqa: F821
    sys.stderr = log
    with open(snakemake.output[0], "w") as fh:  # noqa: F821
        yaml.safe_dump(dict(snakemake.params.config), fh, sort_keys=False)  # noqa: F821
    print(f"wrote {snakemake.output[0]}", file=log)  # noqa: F821
