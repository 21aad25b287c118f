# granwave, local execution (the default): snakemake --profile profiles/local
cores: 2
rerun-incomplete: true
printshellcmds: false
