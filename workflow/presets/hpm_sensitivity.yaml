# HPM's knobs at the table3 preset's pendulum budget: the similarity's temperature beta, the
# weight of the relational terms and the number of z per step in them, one at a time
# (docs/results.md, "What was tried for HPM"). Only the clustering scores are wanted:
#   snakemake -j2 --directory runs/hpm_sensitivity \
#     --configfile workflow/presets/table3.yaml workflow/presets/hpm_sensitivity.yaml \
#     -- $(for m in hpm_beta03 hpm_beta12 hpm_relation3 hpm_samples256; do
#          echo results/eval/pendulum/$m/seed0/clustering.csv; done)
# (the table3 run's hpm is the reference at the defaults).
envs: [pendulum]
seeds: [0]
methods: [hpm, hpm_beta03, hpm_beta12, hpm_relation3, hpm_samples256]
method_table:
  hpm_beta03: {kind: hpm, beta: 0.3}            # sharper similarity: fewer negatives spared
  hpm_beta12: {kind: hpm, beta: 1.2}            # softer: more negatives spared
  hpm_relation3: {kind: hpm, relation_weight: 3.0}
  hpm_samples256: {kind: hpm, relation_samples: 256}
