# CI: every env, two settings per split, a few short episodes. Minutes for the whole pipeline.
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
  episodes_per_setting:
    train: 2
    test: 1
