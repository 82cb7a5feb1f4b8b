# The workflow profile every `snakemake` call here loads (Snakemake finds it through the
# top-level `profiles` link, beside the Snakefile). It makes interruptions safe to rerun:
rerun-incomplete: true   # outputs of jobs killed mid-write are marked incomplete: redo those jobs
keep-going: true         # a failing job fails alone; the jobs that do not need it still run
