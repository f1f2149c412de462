# Cluster execution through Snakemake's SLURM executor:
#   pip install -e '.[slurm]'
#   snakemake --profile profiles/slurm --configfile workflow/presets/paper.yaml
# Site-specific keys (partition, account, QoS) belong here and nowhere else; the rules declare
# threads, mem_mb and runtime themselves (runtime from the cost model, packings.cost).
executor: slurm            # submit every non-local rule as a SLURM job
jobs: 50                   # at most this many jobs queued or running at once
latency-wait: 60           # shared file systems can be slow to show finished outputs
rerun-incomplete: true     # a job killed at its time limit is rerun (and resumes, see README)
retries: 2                 # resubmit a failed job twice: DEM rules continue from checkpoints
printshellcmds: true       # show the command of each job
show-failed-logs: true     # print the log: of a failed rule
keep-going: true           # independent branches (other mu) go on when one fails
default-resources:
  mem_mb: 2000             # rules that declare nothing get 2 GB
  runtime: 30              # ... and 30 minutes
  # slurm_partition: "compute"   # your site's partition
  # slurm_account: "myproject"   # your site's account (or use slurm-no-account below)
# slurm-no-account: true         # sites without accounts
# slurm-qos: "normal"            # your site's QoS, if it uses one
# slurm-status-command: squeue   # sites without SLURM accounting (sacct reports nothing there)
slurm-init-seconds-before-status-checks: 10   # first status query after 10 s
