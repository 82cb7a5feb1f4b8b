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
  # heldout: fresh episodes in the training settings, never trained on; test: episodes in
  # the unseen settings. heldout and test feed the prediction-error evaluation.
  episodes_per_setting:
    train: 1
    heldout: 1
    test: 2

# Which entries of the method table run. Variants are entries (kind + options); an entry's
# `envs` limits it to some envs (the paper ran its ablations on pendulum and halfcheetah), its
# `seeds` to some of `seeds`.
methods: [vanilla, oracle, true_dynamics, cadm, tmcl, ria, hpm, hpm_k1, hpm_k2, hpm_k4, hpm_k5, hpm_euclidean]
method_table:
  vanilla: {kind: vanilla}              # no context
  oracle: {kind: oracle}                # z = log of the true scale factors
  context: {kind: context}              # encoder trained by the prediction loss alone
  true_dynamics: {kind: true_dynamics}  # plans in the true simulator (torch for pendulum, MuJoCo otherwise)
  cadm: {kind: cadm}                    # + backward model (docs/upstream.md)
  tmcl: {kind: tmcl}                    # 3 heads, winner-takes-all, no adaptation
  ria: {kind: ria}                      # relational intervention among z
  hpm: {kind: hpm}                      # the paper's method, k = 3 (section 4.1; hpm.catalog)
  # Figure 5: sensitivity to k (pendulum) and the similarity measure (pendulum, halfcheetah)
  hpm_k1: {kind: hpm, top_k: 1, envs: [pendulum]}
  hpm_k2: {kind: hpm, top_k: 2, envs: [pendulum]}
  hpm_k4: {kind: hpm, top_k: 4, envs: [pendulum]}
  hpm_k5: {kind: hpm, top_k: 5, envs: [pendulum]}
  hpm_euclidean: {kind: hpm, similarity: euclidean, envs: [pendulum, halfcheetah]}

model:                  # docs/upstream.md: 4 x 200 swish, probabilistic ensemble of 5
  hidden: 200
  layers: 4
  ensemble_size: 5
  probabilistic: true
  activation: swish
  history_length: 10    # K: (delta s, a) pairs the context sees

training:               # RIA's budget (HPM builds on RIA): 20 iterations x 50 epochs
  iterations: 20
  epochs: 50
  batch_size: 256       # transitions per ensemble member and step
  segment_length: 5     # steps that share one z (T-MCL, RIA)
  segments_per_trajectory: 4
  learning_rate: 0.001
  weight_decay: 0.0
  episodes_per_iteration: 10

threads:                # per job of the model-heavy rules (Snakemake's -j caps their sum)
  train: 2
  returns: 2
device: auto            # train and returns: CUDA where torch sees a GPU, else the CPU (or: cpu, cuda)

planner:                # CEM as in all three baselines
  kind: cem             # cem, or icem (Pinneri et al. 2020; docs/methods.md, "Planner")
  horizon: 30
  population: 200
  elites: 50
  iterations: 5
  alpha: 0.1
  init_var: 0.25
  noise_beta: 2.0       # icem only: the samples' noise has power spectrum 1/f^beta along the horizon
  population_decay: 1.25  # icem only: iteration i samples population / 1.25^i (at least 2 x elites)
  keep_elites: 0.3      # icem only: this fraction of the elites joins the next iteration and env step
  bounds: cap           # icem only: cap (CEM's variance capped by the distance to the action bounds)
                        #   or clip (the variance uncapped, the samples clipped, as the iCEM paper)
  execute: best         # icem only: the first action of the best sequence seen (the iCEM paper's)
                        #   or of the mean (CEM's)
  particles: 20         # 4 per ensemble member
  rows_per_pass: 4000   # rows of one model pass (envs are grouped); on this CPU one env per
                        # pass (200 x 20 rows) is fastest; 0: all envs at once, for a GPU
  precision: float32    # the planner model's number format: float32, bfloat16 (refused where the
                        # CPU or GPU has no native bfloat16), or auto (bfloat16 where native);
                        # training always fits in float32 (docs/performance.md)

evaluation:
  episodes_per_setting: 10        # MPC episodes per setting (the baselines: 10)
  return_splits: [test, heldout]  # settings that get return episodes (heldout: the training settings)
  prediction_horizons: [1, 5, 10, 20]
  embedding_stride: 5             # z of every 5th held-out step is clustered
