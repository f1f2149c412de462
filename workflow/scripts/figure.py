"""Snakemake wrapper: render one artefact with packings.figures."""

import sys

import matplotlib

matplotlib.use("Agg")

from packings.figures import make  # noqa: E402

sm = snakemake  # noqa: F821
with open(sm.log[0], "w") as log:
    sys.stderr = log
    inputs = {key: list(sm.input[key]) if not isinstance(sm.input[key], str) else [sm.input[key]]
              for key in sm.input.keys()}
    make(sm.params.name, inputs, list(sm.output), dict(sm.params.config))
    print(f"wrote {list(sm.output)}", file=log)
