# The overlay that takes Figure 5 on pendulum (HPM with k = 1 to 5, k = 3 the paper's `hpm`, and
# with Euclidean similarity in place of CDE) from the 3 seeds of runs/figure5-pendulum/ to 8, at
# that slice's budget (the figure4 preset, 5 fits, the quick preset's 3 x 128 model), with
# true_dynamics for the top of the gap; HPM's and true_dynamics' runs are those of
# runs/figure4-pendulum-hpm-ria/ (the same configs); from the repository root:
#   snakemake -j2 all --directory runs/figure5-pendulum-8-seeds --configfile workflow/presets/figure4.yaml runs/figure5-pendulum-8-seeds/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2, 3, 4, 5, 6, 7]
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
