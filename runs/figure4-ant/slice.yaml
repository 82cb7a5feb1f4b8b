# The overlay that made the recorded ant tables (docs/figure4/ant/): seed 0 of HPM and
# true_dynamics (RIA's train job on ant would take about 2.2 hours on one core: not run to the end);
# from the repository root:
#   snakemake -j2 all --directory runs/figure4-ant --configfile workflow/presets/figure4.yaml runs/figure4-ant/slice.yaml
envs: [ant]
seeds: [0]
methods: [true_dynamics, hpm]
model:                  # the quick preset's 3 x 128, which these runs were made with (the preset's is 4 x 200)
  hidden: 128
  layers: 3
