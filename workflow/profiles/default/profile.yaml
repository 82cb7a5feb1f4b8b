# The workflow profile every `snakemake` call here loads (Snakemake finds it through the
# top-level `profiles` link, beside the Snakefile). It makes interruptions safe to rerun:
rerun-incomplete: true   # outputs of jobs killed mid-write are marked incomplete: redo those jobs
keep-going: true         # a failing job fails alone; the jobs that do not need it still run
# Snakemake's job rate limiter (default 100/1s) re-arms a timer of one timespan on every
# scheduling pass while jobs wait for a core, and every finished job starts another chain, so a
# long run makes ever more scheduling passes per second (docs/performance.md, "The scheduler's
# own cost"). Ten seconds makes a tenth of them at the same rate cap; a longer timespan would
# keep the process waiting for its last timers after the run ends:
max-jobs-per-timespan: "1000/10s"
