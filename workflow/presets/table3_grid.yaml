# Table 3's halfcheetah with the settings drawn as the baselines drew them: mass and damping
# factors combined independently (121 training, 64 test settings; docs/upstream.md,
# "Environments"), beside the table3 preset's `together` (11 + 8). The same data volume per
# run (121 x 1 random episodes of 50 steps against table3's 11 x 10) and the same fit:
#   snakemake -j2 all --directory runs/table3_grid \
#     --configfile workflow/presets/table3.yaml workflow/presets/table3_grid.yaml
envs: [halfcheetah]
settings:
  combine: grid
collect:
  episodes_per_setting:
    train: 1
    heldout: 2          # two per setting: the per-episode scores need more than one
    test: 2
