# The overlay that judges the returns claims on pendulum, where the agents learn (docs/results.md,
# "Figure 4"): every method of the figure4 preset at seeds 0-2, with 5 fits (4 rounds of 10 MPC
# episodes, 10,200 transitions per run) instead of 12, which RIA's fit could not afford at three
# seeds here (docs/learning.md, "The figure4 budget"); from the repository root:
#   snakemake -j2 all --directory runs/figure4-pendulum-baselines --configfile workflow/presets/figure4.yaml runs/figure4-pendulum-baselines/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2]
training:
  iterations: 5
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
