# granwave on a SLURM cluster: snakemake --profile profiles/slurm
# Needs the optional extra:  .venv/bin/pip install -e ".[slurm]"
# Each job's runtime, memory and MPI tasks come from the config's `resources` section
# (granwave/schema.yaml), not from here; set your account and partition below.
executor: slurm
jobs: 200
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
