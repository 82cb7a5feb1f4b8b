# A laptop run: pendulum and halfcheetah, the paper's 11 training and 8 test settings,
# three seeds, with the paper's data volume in pendulum (40,800 training transitions per run)
# and smaller fitting budgets and planner than the paper's (docs/environments.md, "The presets").
envs: [pendulum, halfcheetah]
seeds: [0, 1, 2]
episode_length:
  halfcheetah: 200
collect:
  episodes_per_setting:
    train: 18           # 11 settings x 18 x 200 steps = 39,600 random-action transitions per run,
    heldout: 5          #   + 2 x 3 MPC episodes = 40,800 (the paper: 10 random + 190 MPC episodes,
    test: 5             #   40,000 in pendulum, 200,000 in halfcheetah). Five held-out episodes per setting
model:
  hidden: 128
  layers: 3
training:
  iterations: 3         # iteration 0 on the random data, then 3 MPC episodes before each of the other two
  epochs: 3             # per iteration: 9 passes over about 40,000 transitions in all
  episodes_per_iteration: 3
planner:               # a small population and 3 x 3 epochs keep the run under 2 hours
  horizon: 15
  population: 60
  elites: 12
  iterations: 3
  particles: 5
evaluation:
  episodes_per_setting: 1
  return_splits: [test]           # the unseen settings only: half the planning of [test, heldout]
  prediction_horizons: [1, 5, 10]
# The paper's four methods, the references, and all of Figure 5's ablations: k = 1..5 on
# pendulum, the Euclidean similarity on pendulum and halfcheetah (config.yaml's method table).
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm, hpm_k1, hpm_k2, hpm_k4, hpm_k5, hpm_euclidean]
# HPM recomputes its prototypes' similarity weights every 20 steps rather than every step: with
# 204 trajectories they cost several times the step (docs/performance.md, "HPM's similarity refresh").
method_table:
  tmcl: {kind: tmcl, warmup_iterations: 1}  # winner-takes-all from fit 1 of 3 (the default warm-up, 3, covers all)
  hpm: {kind: hpm, similarity_refresh: 20}
  hpm_k1: {kind: hpm, top_k: 1, envs: [pendulum], similarity_refresh: 20}
  hpm_k2: {kind: hpm, top_k: 2, envs: [pendulum], similarity_refresh: 20}
  hpm_k4: {kind: hpm, top_k: 4, envs: [pendulum], similarity_refresh: 20}
  hpm_k5: {kind: hpm, top_k: 5, envs: [pendulum], similarity_refresh: 20}
  hpm_euclidean: {kind: hpm, similarity: euclidean, envs: [pendulum, halfcheetah], similarity_refresh: 20}
threads:                # two one-thread jobs at a time keep both cores busier than one two-thread job
  train: 1
  returns: 1
