# The overlay that puts the baselines as their code computes them beside this project's forms, on
# pendulum at the budget of runs/figure4-pendulum-hpm-ria/ (the figure4 preset, 5 fits, the quick
# preset's 3 x 128 model), seeds 0-2: RIA with its pairwise terms scaled as in RIA's code
# (`pairwise_terms: upstream`) and T-MCL with each member's own head by its squared error
# (`head_choice: upstream`), docs/methods.md; with HPM, and true_dynamics for the top of the
# gap. HPM's, RIA's and true_dynamics' runs are those of runs/figure4-pendulum-hpm-ria/ (the same
# configs); from the repository root:
#   snakemake -j2 all --directory runs/figure4-pendulum-upstream-forms --configfile workflow/presets/figure4.yaml runs/figure4-pendulum-upstream-forms/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2]
methods: [hpm, ria, ria_upstream, tmcl, tmcl_upstream, true_dynamics]
method_table:
  ria_upstream: {kind: ria, pairwise_terms: upstream}
  tmcl_upstream: {kind: tmcl, head_choice: upstream}
training:
  iterations: 5
model:
  hidden: 128
  layers: 3
