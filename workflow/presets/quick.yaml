# A laptop run of the paper's main claims: pendulum and halfcheetah, the paper's settings.
envs: [pendulum, halfcheetah]
seeds: [0, 1, 2]
