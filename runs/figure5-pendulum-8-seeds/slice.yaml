# The overlay that takes two of Figure 5's comparisons on pendulum, k = 3 (HPM) against k = 1 and
# CDE against Euclidean similarity, from the 3 seeds of runs/figure5-pendulum/ to 8, at that
# slice's budget (the figure4 preset, 5 fits, the quick preset's 3 x 128 model), with
# true_dynamics for the top of the gap; HPM's and true_dynamics' runs are those of
# runs/figure4-pendulum-hpm-ria/ (the same configs); from the repository root:
#   snakemake -j2 all --directory runs/figure5-pendulum-8-seeds --configfile workflow/presets/figure4.yaml runs/figure5-pendulum-8-seeds/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2, 3, 4, 5, 6, 7]
methods: [hpm, hpm_k1, hpm_euclidean, true_dynamics]
method_table:          # config.yaml's Figure 5 entries, with the preset hpm's similarity refresh
  hpm_k1: {similarity_refresh: 20}
  hpm_euclidean: {similarity_refresh: 20}
training:
  iterations: 5
model:
  hidden: 128
  layers: 3
