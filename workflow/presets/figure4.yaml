# The paper's Figure 4 (test returns) in the paper's loop shape: one random-action episode per
# training setting, then MPC episodes every iteration (10 per iteration: 11 random and 110 MPC
# episodes of 200 steps per run), 50 epochs per iteration, so that the agents learn the task
# rather than fit random-action data; the four methods with vanilla, oracle and true_dynamics,
# 3 seeds, in pendulum and the claim's two envs, at one budget for every method. Returns in the
# unseen test settings and, beside them, in the training settings (docs/results.md, "Figure 4").
# The model is config.yaml's, the baselines' 4 x 200 ensemble: at this budget it takes vanilla,
# HPM, CaDM and oracle past 30% of the gap in the training settings on halfcheetah, where the
# quick preset's 3 x 128 takes none of them there (docs/learning.md, "The paper's model size").
# The planner is the quick preset's, looking 25 steps ahead in pendulum.
# Its cost exceeds 2 hours on 2 cores by far (RIA's and HPM's fits: docs/learning.md, "The
# figure4 budget"); a slice runs with one more overlay
# that narrows envs, seeds or methods (lists replace; an entry's `seeds` narrows one method's),
# e.g. the recorded ones, runs/figure4-paper-model/slice.yaml (halfcheetah),
# runs/figure4-ant-paper-model/slice.yaml (ant, vanilla) and, with the quick
# preset's 3 x 128 model, runs/figure4/slice.yaml (halfcheetah), runs/figure4-ant/slice.yaml
# (ant), runs/figure4-pendulum/slice.yaml (pendulum), runs/figure4-pendulum-baselines/slice.yaml
# (pendulum, every method, 5 fits), runs/figure4-pendulum-hpm-ria/slice.yaml (pendulum, HPM and
# RIA at 8 seeds, 5 fits), runs/figure4-pendulum-upstream-forms/slice.yaml (pendulum, RIA and
# T-MCL in their code's forms, 5 fits), runs/figure5-pendulum/slice.yaml (pendulum, Figure 5's HPM variants,
# 5 fits), runs/figure5-pendulum-8-seeds/slice.yaml (pendulum, Figure 5's variants at 8 seeds)
# and runs/figure4-rounds/slice.yaml (halfcheetah with 23 rounds), each in its own directory:
#   snakemake -j2 all --directory runs/figure4 --configfile workflow/presets/figure4.yaml runs/figure4/slice.yaml
envs: [pendulum, halfcheetah, ant]
seeds: [0, 1, 2]
episode_length:
  halfcheetah: 200
  ant: 200
collect:
  episodes_per_setting:
    train: 1            # the initial data: one random episode per training setting (11)
    heldout: 1          # random actions in the training settings: prediction error, and the
    test: 1             #   random-action end of the gap in the training and the test settings
training:
  iterations: 12        # iteration 0 on the random data, then 10 MPC episodes before each of the other 11
  epochs: 50            # per iteration, as RIA's budget: 50 passes over the data so far
  episodes_per_iteration: 10
planner:
  horizon: 15
  population: 60
  elites: 12
  iterations: 3
  particles: 5
  by_env:
    pendulum: {horizon: 25}  # at 15 this planner cannot swing the pendulum up from some starts even
                             # in the true dynamics; at 25 it can (docs/environments.md)
evaluation:
  episodes_per_setting: 1
  return_splits: [test, heldout]
  prediction_horizons: [1, 5, 10]
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm]
method_table:
  hpm: {kind: hpm, similarity_refresh: 20}  # as in the quick preset (docs/performance.md)
threads:
  train: 1
  returns: 1
