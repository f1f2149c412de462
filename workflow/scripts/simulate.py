"""Snakemake wrapper: build the scene of one DEM rule, write it next to the run, run it."""

import os
import sys
from pathlib import Path

import yaml

import packings.workflow as wf
from packings.cli import run_logged
from packings.dem.run import simulate
from packings.workflow.cost import job_stop_after_s
from packings.workflow.usage import usage_line

sm = snakemake  # noqa: F821
out = Path(sm.output.run)
scene_path = Path(sm.output.scene)
kind = sm.params.kind
config = sm.params.config
here = scene_path.parent


def rel(path):
    return os.path.relpath(Path(path).resolve(), here.resolve())


if kind == "initial":
    scene = wf.initial_scene(config)
elif kind == "load":
    scene = wf.loading_scene(config, float(sm.wildcards.mu), rel(sm.input.run))
elif kind == "zoom":
    scene = wf.zoom_scene(config, float(sm.wildcards.mu), float(sm.wildcards.rate),
                          sm.input.run, restart_as=rel(sm.input.run))
else:
    raise ValueError(f"unknown simulation kind {kind!r}")
scene["threads"] = int(sm.threads)
scene_path.parent.mkdir(parents=True, exist_ok=True)
scene_path.write_text(yaml.safe_dump(scene, sort_keys=False))


def run(log):
    # Snakemake decides what is stale (it removed the output before this job): a checkpoint
    # of an earlier config's scene is discarded, one of this scene's is continued
    # under a site's job limit the run stops (exit 75) in time to save, and the rule's retries
    # continue it (read from the config, not params: a new limit reruns nothing)
    summary = simulate(scene_path, out, threads=int(sm.threads), log=log, force=True,
                       stop_after_s=job_stop_after_s(sm.config))
    print(f"summary: {summary}", file=log)
    print(usage_line(), file=log)


# exit 75 after SIGTERM/SIGINT (rerun to continue), 74 after a failed write, 2 for a refusal;
# the reason in the rule's log and on the job's stderr
sys.exit(run_logged("simulate", sm.log[0], run))
