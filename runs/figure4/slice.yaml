# The overlay that made the recorded figure4 tables (docs/figure4/): halfcheetah, seeds 0-2 for
# the claim's pair (HPM, RIA) and true_dynamics, seeds 0-1 for the other methods; from the
# repository root:
#   snakemake -j2 all --directory runs/figure4 --configfile workflow/presets/figure4.yaml runs/figure4/slice.yaml
envs: [halfcheetah]
seeds: [0, 1, 2]
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm]
method_table:
  vanilla: {seeds: [0, 1]}
  oracle: {seeds: [0, 1]}
  cadm: {seeds: [0, 1]}
  tmcl: {seeds: [0, 1]}
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
