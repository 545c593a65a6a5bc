# Generic cluster submission (any Snakemake version): each job through `sbatch`, its state from
# workflow/profiles/sbatch/status (sacct, then scontrol). Use: --profile workflow/profiles/sbatch.
# Add -p PARTITION -A ACCOUNT (and anything your site needs) to the sbatch line.
cluster: "mkdir -p .snakemake/slurm_logs && sbatch --parsable -J trajcast-{rule} -c {threads} --mem {resources.mem_mb} -t {resources.runtime} -o .snakemake/slurm_logs/{rule}-%j.log"
cluster-status: "status"  # beside this file
cluster-cancel: scancel
jobs: 100
retries: 2
latency-wait: 60
keep-going: true
rerun-incomplete: true
