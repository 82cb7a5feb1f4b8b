# The overlay that made the recorded pendulum tables (docs/figure4/pendulum/): the figure4 budget on
# pendulum (horizon 25), vanilla, oracle, HPM and true_dynamics at seeds 0-2; from the repository root:
#   snakemake -j2 all --directory runs/figure4-pendulum --configfile workflow/presets/figure4.yaml runs/figure4-pendulum/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2]
methods: [vanilla, oracle, hpm, true_dynamics]
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
