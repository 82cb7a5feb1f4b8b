# The overlay that made the recorded halfcheetah tables at the figure4 preset's own model, the
# baselines' 4 x 200 ensemble (docs/learning.md, "The paper's model size"; runs/figure4/slice.yaml
# ran the quick preset's 3 x 128): vanilla, HPM, TMCL and CaDM at seeds 0-2, oracle and
# RIA at 0-1, true_dynamics at seed 0 (no model enters the latter's planning); from the repository root:
#   snakemake -j2 all --directory runs/figure4-paper-model --configfile workflow/presets/figure4.yaml runs/figure4-paper-model/slice.yaml
envs: [halfcheetah]
seeds: [0, 1, 2]
methods: [vanilla, oracle, tmcl, cadm, ria, hpm, true_dynamics]
method_table:
  ria: {seeds: [0, 1]}
  oracle: {seeds: [0, 1]}
  true_dynamics: {seeds: [0]}
