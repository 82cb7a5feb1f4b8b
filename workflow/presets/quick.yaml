# A laptop run: pendulum and halfcheetah, the paper's 11 training and 8 test settings,
# three seeds, with smaller training budgets and planner than the paper's (docs/environments.md, "The presets").
envs: [pendulum, halfcheetah]
seeds: [0, 1, 2]
episode_length:
  halfcheetah: 200
collect:
  episodes_per_setting:
    train: 1
    heldout: 1
    test: 1
model:
  hidden: 128
  layers: 3
training:
  iterations: 5
  epochs: 20
  episodes_per_iteration: 4
planner:
  horizon: 15
  population: 100
  elites: 20
  iterations: 3
  particles: 5
evaluation:
  episodes_per_setting: 1
  return_splits: [test]           # the unseen settings only: half the planning of [test, train]
  prediction_horizons: [1, 5, 10]
# The paper's four methods, the references, and all of Figure 5's ablations: k = 1..5 on
# pendulum, the Euclidean similarity on pendulum and halfcheetah (config.yaml's method table).
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm, hpm_k1, hpm_k2, hpm_k4, hpm_k5, hpm_euclidean]
threads:                # two one-thread jobs at a time keep both cores busier than one two-thread job
  train: 1
  returns: 1
