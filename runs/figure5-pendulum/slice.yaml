# The overlay that judges the paper's Figure 5 on pendulum where the agents learn: HPM with
# k = 3 (the paper's), k = 1, 2, 4 and 5 and Euclidean similarity at the budget of
# runs/figure4-pendulum-baselines/slice.yaml (the figure4 preset, 5 fits, the quick preset's
# 3 x 128 model), seeds 0-2, with true_dynamics for the top of the gap; every variant with the
# similarity refresh of the preset's hpm (docs/performance.md); from the repository root:
#   snakemake -j2 all --directory runs/figure5-pendulum --configfile workflow/presets/figure4.yaml runs/figure5-pendulum/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2]
methods: [hpm, hpm_k1, hpm_k2, hpm_k4, hpm_k5, hpm_euclidean, true_dynamics]
method_table:          # config.yaml's Figure 5 entries, with the preset hpm's similarity refresh
  hpm_k1: {similarity_refresh: 20}
  hpm_k2: {similarity_refresh: 20}
  hpm_k4: {similarity_refresh: 20}
  hpm_k5: {similarity_refresh: 20}
  hpm_euclidean: {similarity_refresh: 20}
training:
  iterations: 5
model:
  hidden: 128
  layers: 3
