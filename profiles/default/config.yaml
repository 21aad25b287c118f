# granwave's workflow profile: Snakemake reads it by itself (profiles/default beside the
# Snakefile), under any --profile given. After Ctrl-C or a killed job, the plain
# `snakemake --cores 2` reruns the interrupted jobs (their outputs are marked incomplete)
# instead of asking for --rerun-incomplete; a vibrated run with checkpoints resumes from
# its last one.
rerun-incomplete: true
