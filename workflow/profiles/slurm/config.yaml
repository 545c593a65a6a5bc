# Snakemake's own Slurm executor (Snakemake >= 7.19; Debian 12 has 7.21): one sbatch job per
# workflow job, with --cpus-per-task from the rule's threads, --mem from mem_mb and -t from
# runtime (minutes; workflow/config.yaml, `resources`). Use: --profile workflow/profiles/slurm.
# On a real cluster, set your partition and account (here or on the command line):
#   --default-resources slurm_partition=PART slurm_account=ACCOUNT
# (without them Snakemake takes sinfo's default partition and guesses the account from sacct).
slurm: true
jobs: 100              # at most this many jobs queued or running at once
retries: 2             # on top of a rule's own `retries` (bootstrap): a failed job runs again
latency-wait: 60       # shared file systems: wait this long for outputs to appear
keep-going: true       # a failed shard does not stop the others; the workflow still fails at the end
rerun-incomplete: true
printshellcmds: true
