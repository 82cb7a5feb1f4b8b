# The overlay that measures what the paper's model size does at the figure4 budget on halfcheetah
# (docs/learning.md, "The paper's model size"): the baselines' 4 x 200 ensemble (config.yaml's)
# instead of the preset's 3 x 128, everything else as the preset; vanilla at seeds 0-2, HPM at 0-1,
# TMCL, CaDM, oracle and true_dynamics at seed 0 (no model enters the latter's planning); from the
# repository root:
#   snakemake -j2 all --directory runs/figure4-paper-model --configfile workflow/presets/figure4.yaml runs/figure4-paper-model/slice.yaml
envs: [halfcheetah]
seeds: [0, 1, 2]
methods: [vanilla, oracle, tmcl, cadm, hpm, true_dynamics]
method_table:
  tmcl: {seeds: [0]}
  cadm: {seeds: [0]}
  hpm: {seeds: [0, 1]}
  oracle: {seeds: [0]}
  true_dynamics: {seeds: [0]}
model:
  hidden: 200
  layers: 4
