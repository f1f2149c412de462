"""Snakemake wrapper: run the preset's pilot and write pilot.csv and pilot.json."""

import sys
from pathlib import Path

from packings.cli import run_logged
from packings.workflow import pilot

sm = snakemake  # noqa: F821


def run(log):
    config = sm.params.config
    measured = pilot.measure(config, budget_s=float(config['pilot_budget_s']), log=log)
    table = pilot.write(config, measured, Path(sm.output.csv).parent)
    print(table.to_string(index=False), file=log)


sys.exit(run_logged("pilot", sm.log[0], run))
