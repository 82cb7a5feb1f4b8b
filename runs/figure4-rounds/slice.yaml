# The overlay that measures how far more rounds of MPC data take an agent on halfcheetah
# (docs/learning.md, "More rounds"): the figure4 budget with 23 rounds of 10 MPC episodes instead
# of 11 (48,200 transitions per run), vanilla and HPM at seeds 0-1, oracle and true_dynamics at seed 0;
# from the repository root:
#   snakemake -j2 all --directory runs/figure4-rounds --configfile workflow/presets/figure4.yaml runs/figure4-rounds/slice.yaml
envs: [halfcheetah]
seeds: [0, 1]
methods: [vanilla, oracle, hpm, true_dynamics]
method_table:
  oracle: {seeds: [0]}
  true_dynamics: {seeds: [0]}
training:
  iterations: 24
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
