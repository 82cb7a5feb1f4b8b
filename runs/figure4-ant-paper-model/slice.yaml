# The overlay that made the recorded ant tables at the figure4 preset's own model, the
# baselines' 4 x 200 ensemble (docs/figure4/ant-paper-model/; docs/learning.md, "What keeps an
# agent from learning ant"): vanilla and true_dynamics at seed 0, the probe of whether the
# budget learns ant at all before the costlier methods run there (runs/figure4-ant/slice.yaml
# ran HPM at the quick preset's 3 x 128); from the repository root:
#   snakemake -j2 all --directory runs/figure4-ant-paper-model --configfile workflow/presets/figure4.yaml runs/figure4-ant-paper-model/slice.yaml
envs: [ant]
seeds: [0]
methods: [true_dynamics, vanilla]
