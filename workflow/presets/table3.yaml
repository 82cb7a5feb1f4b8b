# The paper's Table 3 (clustering of z) in all four of its environments, with the four methods
# it compares given the same data and the same fitting budget (docs/results.md, "Table 3").
# Pendulum with 60% of the paper's data volume (24,200 of 40,000 transitions per run); swimmer,
# halfcheetah and slim_humanoid with 50-step episodes, a quarter of pendulum's data per run, so
# that the whole preset fits in 2 hours on 2 cores (docs/environments.md, "The presets"; HPM's
# and RIA's steps cost the most, HPM's in proportion to the trajectories). Clustering needs a
# model of the dynamics, not planning quality, so the planner is small and the returns are
# only a check.
#   snakemake -j2 all --directory runs/table3 --configfile workflow/presets/table3.yaml
envs: [pendulum, swimmer, halfcheetah, slim_humanoid]
seeds: [0, 1, 2]
episode_length:
  swimmer: 50
  halfcheetah: 50
  slim_humanoid: 50
collect:
  episodes_per_setting:
    train: 10           # pendulum: 11 settings x 10 x 200 steps = 22,000 random-action transitions per run,
    heldout: 5          #   + 11 MPC episodes = 24,200 (the paper: 10 random + 190 MPC episodes, 40,000);
    test: 5             #   the 50-step envs: 5,500 + 550. Five held-out episodes per setting in both splits
training:
  iterations: 2         # iteration 0 on the random data, iteration 1 after 11 MPC episodes (settings drawn at random)
  epochs: 10            # per iteration: 20 passes over the data in all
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
