# The paper's Table 3 (clustering of z) at the paper's data volume (about 40,000 transitions per run), with
# the four methods it compares given the same data and the same fitting budget; pendulum only
# (docs/results.md, "Table 3 at the paper's data volume"). Clustering needs a model of the
# dynamics, not planning quality, so the planner is small and the returns are only a check.
#   snakemake -j2 all --configfile workflow/presets/table3.yaml
envs: [pendulum]
seeds: [0, 1, 2]
collect:
  episodes_per_setting:
    train: 18           # 11 settings x 18 x 200 steps = 39,600 random-action transitions per run,
    heldout: 5          #   + 11 MPC episodes = 41,800 (the paper: 10 random + 190 MPC episodes, 40,000)
    test: 5             # five held-out episodes per setting in both splits: per-episode scores
training:
  iterations: 2         # iteration 0 on the random data, iteration 1 after 11 MPC episodes (settings drawn at random)
  epochs: 10            # per iteration: 20 passes over about 40,000 transitions in all
  episodes_per_iteration: 11
methods: [tmcl, cadm, ria, hpm]
method_table:
  tmcl: {kind: tmcl, warmup_iterations: 1}  # winner-takes-all from iteration 1 (of 2)
threads:
  train: 1
  returns: 1
planner:
  horizon: 10
  population: 50
  elites: 10
  iterations: 2
  particles: 5
evaluation:
  episodes_per_setting: 1
  return_splits: [test]
  prediction_horizons: [1, 5, 10]
