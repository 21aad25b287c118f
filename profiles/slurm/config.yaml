# granwave on a SLURM cluster: snakemake --profile profiles/slurm
# Needs the optional extra:  .venv/bin/pip install -c constraints.txt -e ".[slurm]"
# Each job's runtime, memory and MPI tasks come from the config's `resources` section
# (granwave/schema.yaml), not from here; set your account and partition below, or give
# them on the command line: --default-resources slurm_account=A slurm_partition=P
# Checked end to end on a single-node SLURM 22.05 with accounting (bench/results/slurm.md).
executor: slurm
jobs: 200
# With the slurm executor `cores` only caps the cores of the jobs in flight at once, as
# `jobs` caps their number (the Snakefile's mpi_ranks check skips a run without --cores;
# the single-node check of bench/results/slurm.md ran with this line).
cores: 200
latency-wait: 60
rerun-incomplete: true
retries: 1
# A cluster without SLURM accounting (sacct: "Slurm accounting storage is disabled"):
# the plugin's default status query fails and the workflow waits forever; add
#   slurm-status-command: squeue
# (needs MinJobAge >= 120 s in slurm.conf; the default is 300 s).
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
