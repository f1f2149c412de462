#!/usr/bin/env bash
# Run the smoke preset's DEM and analysis through `--profile profiles/slurm` on a one-node SLURM
# cluster on localhost, as an ensemble ($SMOKE_SEEDS, default three seeds: their chains are
# submitted side by side), and check that every run file equals the local run's bit for bit.
# Needs root (apt-get install slurm-wlm munge if missing). Tears the cluster down on any exit.
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/local_cluster.sh
local_cluster
# a copy of the tracked workflow, so the SLURM run cannot touch the local results
git ls-files -z | xargs -0 -I{} cp --parents {} "$work/"
seeds="${SMOKE_SEEDS:-seeds=[1,2,3]}"
target=results/smoke/analysis/table1.csv
(cd "$work" && timeout 1200 snakemake "$target" --profile profiles/slurm --slurm-no-account \
   --slurm-status-command squeue --configfile workflow/presets/smoke.yaml --config "$seeds") \
  2>&1 | tee "$work/slurm.log"
# the realisations' initial packings were all submitted before the first job finished
python - "$work/slurm.log" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
first_done = text.find("(Rule: initial)")
submitted = len(re.findall(r"^(?:local)?rule initial:", text[:first_done], re.M))
assert first_done > 0 and submitted >= 2, f"{submitted} initial job(s) before the first finished"
print(f"slurm: {submitted} realisations' initial jobs submitted side by side")
PY
test -s "$repo/$target" || snakemake "$target" --cores 2 --configfile workflow/presets/smoke.yaml \
  --config "$seeds"
python - "$work/results/smoke" "$repo/results/smoke" <<'PY'
import glob, os, sys
import h5py, numpy as np
def data(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out
slurm, local = sys.argv[1:]
runs = sorted(glob.glob(f"{slurm}/seed*/sim/*.h5"))
assert runs, "the SLURM run produced no run files"
for path in runs:
    a, b = data(path), data(path.replace(slurm, local))
    same = set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)
    print(f"{os.path.relpath(path, slurm)}: {'identical' if same else 'DIFFERENT'}")
    assert same, path
seeds = {os.path.relpath(p, slurm).split("/")[0] for p in runs}
assert len(seeds) >= 2, seeds
print(f"slurm: {len(runs)} run files of {len(seeds)} realisations identical to the local run")
PY
