# Local execution defaults (auto-loaded by Snakemake 9 from profiles/default/).
cores: 2                 # a 2-core laptop; override with --cores N
printshellcmds: true     # show the command of each job
show-failed-logs: true   # print the log: of a failed rule
rerun-incomplete: true   # redo outputs left incomplete by an interrupted run
keep-going: false        # stop at the first failure
