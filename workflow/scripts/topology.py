"""Snakemake wrapper: topology of every frame of one run."""

import sys

import numba

from packings.analysis.runs import topology_of_run
from packings.workflow.usage import usage_line

sm = snakemake  # noqa: F821
numba.set_num_threads(min(sm.threads, numba.config.NUMBA_NUM_THREADS))  # the rule's share
flag = sm.params.config["topology"]["complex"] == "flag"
distance = sm.params.config["topology"]["distance"]
with open(sm.log[0], "w") as log:
    sys.stderr = log
    if sm.params.kind == "zoom":
        measures, distances = topology_of_run(
            sm.input.run, sm.output.diagrams, flag=flag, log=log, distance=distance,
            rate=float(sm.wildcards.rate))
        distances.to_csv(sm.output.distances, index=False)
    else:
        measures, _ = topology_of_run(sm.input.run, None, flag=flag, distances=False, log=log)
    measures.to_csv(sm.output.measures, index=False)
    print(f"wrote {len(measures)} measure rows", file=log)
    print(usage_line(), file=log)
