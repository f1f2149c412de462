# Sourced by the SLURM tests: installs SLURM and munge if missing and the `slurm` extra, makes a
# work folder ($work) and brings a one-node cluster up in it ($state), with the arguments given
# to `local_cluster` (e.g. --max-time 1) passed to local-cluster.sh; torn down on any exit.
repo=$PWD
export PATH="$repo/.venv/bin:$PATH"

local_cluster() {
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
  fi
  python -m pip install -q -e '.[slurm]'
  work=$(mktemp -d)
  state="$work/cluster"
  trap 'profiles/slurm/local-cluster.sh down "$state" || true; rm -rf "$work"' EXIT
  profiles/slurm/local-cluster.sh up "$state" "$@"
  export SLURM_CONF="$state/slurm.conf"
}
