# The table3 preset's pendulum with twice its fit (2 x 20 epochs): whether the fit, not the
# data, limits the clustering of z at that data volume (docs/results.md, "What was tried for HPM").
#   snakemake -j2 all --directory runs/table3_long_fit \
#     --configfile workflow/presets/table3.yaml workflow/presets/table3_long_fit.yaml
envs: [pendulum]
training:
  epochs: 20
