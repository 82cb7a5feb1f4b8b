# The overlay that puts HPM against RIA, the baseline runs/figure4-pendulum-baselines/ could not
# separate from it at three seeds, on pendulum at that slice's budget (the figure4 preset, 5 fits,
# the quick preset's 3 x 128 model) at seeds 0-7, with true_dynamics for the top of the gap
# (docs/results.md, "Figure 4"); from the repository root:
#   snakemake -j2 all --directory runs/figure4-pendulum-hpm-ria --configfile workflow/presets/figure4.yaml runs/figure4-pendulum-hpm-ria/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2, 3, 4, 5, 6, 7]
methods: [hpm, ria, true_dynamics]
training:
  iterations: 5
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
