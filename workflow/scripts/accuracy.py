"""Snakemake wrapper for the accuracy-cost study (logic in packings.workflow.study)."""

import sys

import matplotlib

matplotlib.use("Agg")

from packings.workflow import study  # noqa: E402

sm = snakemake  # noqa: F821
with open(sm.log[0], "w") as log:
    sys.stderr = log
    if sm.rule == "accuracy_knob":
        study.run_knob(sm.wildcards.knob, sm.params.config, list(sm.input.zoom), sm.output[0],
                       log=log)
    elif sm.rule == "accuracy_cost_model":
        study.cost_model_table(sm.params.config, sm.params.benchmarks).to_csv(sm.output[0],
                                                                                index=False)
    else:
        study.combine(list(sm.input.knobs), sm.input.cost, sm.output.table, sm.output.pdf,
                      sm.output.png, sm.params.config)
    print(f"{sm.rule}: wrote {list(sm.output)}", file=log)
