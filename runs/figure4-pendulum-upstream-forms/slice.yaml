# The overlay that puts the baselines as their code computes them beside this project's forms, on
# pendulum at the budget of runs/figure4-pendulum-baselines/ (the figure4 preset, 5 fits, the quick
# preset's 3 x 128 model), seeds 0-4: RIA with its pairwise terms scaled as in RIA's code
# (`pairwise_terms: upstream`) and T-MCL with each member's own head by its squared error
# (`head_choice: upstream`), docs/methods.md; with T-MCL in its default form, CaDM (one form:
# nothing of it differs from its code's), HPM, and true_dynamics for the top of the gap, so that
# HPM meets every baseline at 5 seeds. RIA in its default form is the pendulum-baselines
# slice's, seeds 0-2 (the same configs; BLAS on the Zen 3 class machine repeats those runs to
# the digit, docs/results.md); from the repository root:
#   snakemake -j2 all --directory runs/figure4-pendulum-upstream-forms --configfile workflow/presets/figure4.yaml runs/figure4-pendulum-upstream-forms/slice.yaml
envs: [pendulum]
seeds: [0, 1, 2, 3, 4]
methods: [hpm, cadm, ria_upstream, tmcl, tmcl_upstream, true_dynamics]
method_table:
  ria_upstream: {kind: ria, pairwise_terms: upstream}
  tmcl_upstream: {kind: tmcl, head_choice: upstream}
training:
  iterations: 5
model:
  hidden: 128
  layers: 3
