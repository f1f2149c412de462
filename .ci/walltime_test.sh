#!/usr/bin/env bash
# A DEM rule that needs several times the site's wall-time limit, run through the SLURM profile on
# a one-node cluster whose partition has MaxTime = 1 minute (sbatch refuses longer requests), with
# --config max_job_minutes=1: it completes as jobs in turn, each continuing from the checkpoint of
# the one before, bit-identical to one uninterrupted local run. Needs root (slurm-wlm, munge).
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/local_cluster.sh
local_cluster --max-time 1
for copy in local slurm; do
  mkdir -p "$work/$copy"
  git ls-files -z | xargs -0 -I{} cp --parents {} "$work/$copy/"
  cat > "$work/$copy/walltime.yaml" <<'YAML'
preset: walltime
seed: 7
particles: {count: 250}
mu: [0.1]
preparation: {strain_rate: 1.0e-2}
loading: {strain_rate: 2.0e-6, phi_max: 0.70, series_every_strain: 5.0e-4, frames_every_strain: 2.0e-2}
YAML
done
target=results/walltime/seed7/sim/load_mu0.1.h5
start=$(date +%s)
(cd "$work/local" && snakemake "$target" --cores 2 --configfile walltime.yaml --quiet)
echo "walltime: one local job took $(( $(date +%s) - start )) s"
start=$(date +%s)
(cd "$work/slurm" && timeout 2700 snakemake "$target" --profile profiles/slurm --slurm-no-account \
   --slurm-status-command squeue --configfile walltime.yaml --config max_job_minutes=1)
echo "walltime: through 1-minute SLURM jobs $(( $(date +%s) - start )) s"
python - "$work/slurm/$target" "$work/local/$target" <<'PY'
import sys
import h5py, numpy as np
def data(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
        attempts = int(f.attrs.get("summary_attempts", 1))
    return out, attempts
(slurm, attempts), (local, _) = data(sys.argv[1]), data(sys.argv[2])
assert set(slurm) == set(local) and all(np.array_equal(slurm[k], local[k]) for k in local), \
    "the run made of 1-minute jobs differs from the local run"
assert attempts >= 3, f"the rule needed only {attempts} job(s): not 3 times the limit"
print(f"walltime: {attempts} SLURM jobs of at most 1 minute, run file identical to the local run")
PY
