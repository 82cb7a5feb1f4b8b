# The paper's protocol (HPM, appendix A.1). Presets in workflow/presets/ overlay this file:
#   snakemake -j2 all --configfile workflow/presets/smoke.yaml
# The schema workflow/schemas/config.schema.yaml documents and validates every key.

base_seed: 0            # every random draw of every stage derives from this and its names
seeds: [0, 1, 2, 3, 4]  # training runs per (env, method): five, as in the paper

envs: [pendulum, halfcheetah, swimmer, ant, slim_humanoid, hopper]

episode_length:         # steps per episode; no early termination
  pendulum: 200
  halfcheetah: 1000
  swimmer: 500
  ant: 1000
  slim_humanoid: 1000
  hopper: 500

settings:
  # How a two-parameter env (mass and damping, or mass and length) turns one factor list
  # into settings: "together" scales both by the same factor (11 training, 8 test
  # settings in every env, as the paper's single list per env suggests); "grid" takes
  # every combination (121 and 64).
  combine: together
  factors:
    train: [0.75, 0.80, 0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.15, 1.20, 1.25]
    test: [0.2, 0.4, 0.5, 0.7, 1.3, 1.5, 1.6, 1.8]

collect:
  # Random-action episodes per setting. train: the initial data of every training run
  # (11 settings x 1 = 11 episodes, close to the baselines' 10 random episodes);
  # test: held-out data in unseen settings for the prediction-error evaluation.
  episodes_per_setting:
    train: 1
    test: 2
