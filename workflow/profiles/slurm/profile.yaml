# Snakemake on a Slurm cluster, through snakemake-executor-plugin-slurm (environment.lock):
#
#   snakemake --profile workflow/profiles/slurm all [--configfile workflow/presets/quick.yaml]
#
# Every job is an sbatch job on the shared file system; this process only submits and polls.
# Threads per job come from the config's `threads:` (they fix the torch thread count, and so the
# numbers); memory and runtime come from each rule's `resources:`. docs/cluster.md.
executor: slurm
jobs: 200                       # jobs queued in Slurm at once
latency-wait: 60                # shared file systems can show a finished job's outputs late
# A cluster without accounting (no slurmdbd), like the single-node one CI starts: no account
# to charge, and status from squeue, which sees a finished job for MinJobAge (keep >= 120 s).
# On a cluster with accounting, drop these two lines and pass --slurm-account or set
# slurm_account below.
slurm-no-account: true
slurm-status-command: squeue
default-resources:
  slurm_partition: main         # your cluster's partition: --default-resources slurm_partition=NAME
  mem_mb: 1000                  # for a rule that sets none (every rule here does)
  runtime: 30                   # minutes
# A GPU for the model jobs, where the cluster has one (they use it with `device: auto`):
#   --set-resources train:gpu=1 returns:gpu=1
