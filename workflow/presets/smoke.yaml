# CI: every env, two settings per split, short episodes, tiny models and planner.
# Minutes for the whole pipeline on 2 cores.
seeds: [0]
episode_length:
  pendulum: 20
  halfcheetah: 20
  swimmer: 20
  ant: 20
  slim_humanoid: 20
  hopper: 20
settings:
  factors:
    train: [0.75, 1.25]
    test: [0.5, 1.5]
collect:
  episodes_per_setting:  # two held-out episodes per setting: the per-episode clustering scores need them
    train: 2
    heldout: 2
    test: 2
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm, hpm_k1, hpm_euclidean]
# Every method runs in pendulum and halfcheetah; the four other envs run vanilla, true_dynamics
# and hpm (each job costs seconds of imports here, and CI runs this preset more than once).
method_table:
  oracle: {envs: [pendulum, halfcheetah]}
  cadm: {envs: [pendulum, halfcheetah]}
  tmcl: {envs: [pendulum, halfcheetah], warmup_iterations: 1}  # winner-takes-all in the second fit
  ria: {envs: [pendulum, halfcheetah]}
model:
  hidden: 32
  layers: 2
  ensemble_size: 2
training:
  iterations: 2
  epochs: 2
  batch_size: 32
  segments_per_trajectory: 2
  episodes_per_iteration: 2
threads:               # tiny models: two one-thread jobs at a time beat one two-thread job
  train: 1
  returns: 1
planner:
  horizon: 5
  population: 20
  elites: 5
  iterations: 2
  particles: 2
evaluation:
  episodes_per_setting: 1
  prediction_horizons: [1, 5]
