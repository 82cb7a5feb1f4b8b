"""CEM, iCEM and MPC: optimum of a known objective, batching invariance, pendulum swing-up."""

import numpy as np
import pytest
import torch
from paper_config import dynamics, planner

from hpm import envs
from hpm.interaction import make_envs, run_episodes
from hpm.planning import icem
from hpm.planning.cem import optimize
from hpm.planning.mpc import MPC, true_objective_factory

CONFIG = planner(horizon=4, population=200, elites=20, iterations=20, alpha=0.1, init_var=0.25)


def quadratic(targets):
    return lambda actions: -((actions - targets[:, None]) ** 2).sum(dim=(-1, -2))


def generators(seeds):
    return [torch.Generator().manual_seed(s) for s in seeds]


def test_cem_finds_the_optimum_of_a_known_objective():
    targets = torch.tensor([[[0.5, -0.3]] * 4, [[-0.4, 0.6]] * 4])
    solution = optimize(quadratic(targets), torch.zeros(2, 4, 2), CONFIG, generators([0, 1]))
    torch.testing.assert_close(solution, targets, atol=0.03, rtol=0)


def test_cem_respects_the_bounds():
    targets = torch.full((1, 4, 2), 3.0)  # optimum outside [-1, 1]
    solution = optimize(quadratic(targets), torch.zeros(1, 4, 2), CONFIG, generators([0]))
    # samples never leave the bounds; the variance cap slows the approach to them (PETS)
    assert solution.max() <= 1.0 and solution.min() > 0.6


def test_batched_planning_equals_separate_calls():
    targets = torch.randn(5, 4, 2, generator=torch.Generator().manual_seed(3)).clamp(-0.9, 0.9)
    seeds = [10, 11, 12, 13, 14]
    batched = optimize(quadratic(targets), torch.zeros(5, 4, 2), CONFIG, generators(seeds))
    for i in range(5):
        alone = optimize(quadratic(targets[i:i + 1]), torch.zeros(1, 4, 2), CONFIG, generators([seeds[i]]))
        torch.testing.assert_close(alone[0], batched[i], rtol=0, atol=0)


ICEM = planner(kind="icem", horizon=4, population=200, elites=20, iterations=20, alpha=0.1, init_var=0.25,
               noise_beta=2.0, population_decay=1.25, keep_elites=0.3)


@pytest.mark.parametrize("kind", ["cem", "icem"])
def test_non_finite_values_rank_last(kind):
    """A diverged model can rate a plan +inf (an infinite velocity): that plan is no elite, as NaN is not."""
    targets = torch.full((1, 4, 2), 0.5)

    def diverging_below(actions):
        values = quadratic(targets)(actions)
        far = actions[..., 0, 0] < -0.3
        return torch.where(far, torch.where(actions[..., 0, 1] < 0, torch.inf, torch.nan), values)

    if kind == "cem":
        solution = optimize(diverging_below, torch.zeros(1, 4, 2), CONFIG, generators([0]))
    else:
        solution = icem.optimize(diverging_below, torch.zeros(1, 4, 2), ICEM, generators([0])).best
    torch.testing.assert_close(solution, targets, atol=0.05, rtol=0)


def test_icem_with_white_noise_no_decay_and_no_kept_elites_is_cem():
    targets = torch.tensor([[[0.5, -0.3]] * 4, [[-0.4, 0.6]] * 4])
    plain = planner(kind="icem", horizon=4, population=200, elites=20, iterations=20, alpha=0.1, init_var=0.25,
                    noise_beta=0.0, population_decay=1.0, keep_elites=0.0)
    result = icem.optimize(quadratic(targets), torch.zeros(2, 4, 2), plain, generators([0, 1]))
    cem = optimize(quadratic(targets), torch.zeros(2, 4, 2), CONFIG, generators([0, 1]))
    torch.testing.assert_close(result.mean, cem, rtol=0, atol=0)  # draw for draw
    # what it executes is the best sample seen, which is at least as good as CEM's mean here
    assert (quadratic(targets)(result.best[:, None]) >= quadratic(targets)(cem[:, None]) - 1e-3).all()


def test_icem_finds_the_optimum_of_a_known_objective_with_a_shrinking_population():
    targets = torch.tensor([[[0.5, -0.3]] * 4, [[-0.4, 0.6]] * 4])
    counted = []

    def objective(actions):
        counted.append(actions.shape[1])
        return quadratic(targets)(actions)
    result = icem.optimize(objective, torch.zeros(2, 4, 2), ICEM, generators([0, 1]))
    torch.testing.assert_close(result.best, targets, atol=0.05, rtol=0)
    torch.testing.assert_close(result.mean, targets, atol=0.05, rtol=0)
    assert (quadratic(targets)(result.best[:, None]) > -0.005).all()  # the maximum is 0
    # 200, 160, 128, ... never below 2 x 20, plus 6 kept elites from the second iteration on and the mean at the last
    assert counted[:3] == [200, 160 + 6, 128 + 6] and counted[-1] == 40 + 6 + 1
    assert sum(counted) == icem.samples_per_step(ICEM) - 6  # the first step carries no elites into iteration 0
    assert icem.population_sizes(ICEM) == [max(40, -(-200 // 1.25**i)) for i in range(20)]
    assert result.elites.shape == (2, 20, 4, 2)


def test_icem_carries_the_previous_steps_elites_and_executes_the_best():
    targets = torch.full((1, 4, 2), 0.7)
    previous = targets[:, None].expand(1, 20, 4, 2).clone()  # last step's elites sit on the optimum
    one_iteration = planner(**{**ICEM.__dict__, "iterations": 1, "population": 10, "elites": 5})
    result = icem.optimize(quadratic(targets), torch.zeros(1, 4, 2), one_iteration, generators([0]), previous)
    torch.testing.assert_close(result.best, targets)  # a carried elite was the best, and is what is executed


def test_icem_clipping_reaches_an_optimum_on_the_bounds_that_the_variance_cap_approaches_slowly():
    targets = torch.full((1, 4, 2), 3.0)  # optimum outside [-1, 1]: the best sequence is all 1
    seen = []

    def objective(actions):
        seen.append(actions)
        return quadratic(targets)(actions)
    capped = icem.optimize(objective, torch.zeros(1, 4, 2), ICEM, generators([0]))
    clipped = icem.optimize(objective, torch.zeros(1, 4, 2), planner(**{**ICEM.__dict__, "bounds": "clip"}),
                            generators([0]))
    assert all(float(a.abs().max()) <= 1.0 for a in seen)  # no sample leaves the bounds either way
    # clipped samples land on the bound; capped ones approach it (the cap keeps 2 std inside it, so
    # only a sample drawn at the noise's clip reaches it), as their spread shrinks with the distance
    assert int((clipped.best == 1.0).sum()) > int((capped.best == 1.0).sum())
    assert (capped.mean < 1.0).all() and float(clipped.best.mean()) > float(capped.best.mean())


def test_planner_bounds_and_execute_values_that_are_not_known_are_refused():
    with pytest.raises(ValueError, match="bounds 'wrap' is not one of cap, clip"):
        planner(**{**ICEM.__dict__, "bounds": "wrap"})
    with pytest.raises(ValueError, match="execute 'last' is not one of best, mean"):
        planner(**{**ICEM.__dict__, "execute": "last"})


def test_coloured_noise_has_unit_variance_and_correlates_in_time_with_beta():
    def lag_one(noise):
        return float((noise[..., 1:] * noise[..., :-1]).mean())
    white = icem.coloured_noise(0.0, (4000,), 30, torch.Generator().manual_seed(0))
    pink = icem.coloured_noise(1.0, (4000,), 30, torch.Generator().manual_seed(0))
    red = icem.coloured_noise(2.0, (4000,), 30, torch.Generator().manual_seed(0))
    for noise in (white, pink, red):
        assert abs(float(noise.var()) - 1.0) < 0.05
    assert abs(lag_one(white)) < 0.05 < lag_one(pink) < lag_one(red)
    again = icem.coloured_noise(2.0, (4000,), 30, torch.Generator().manual_seed(0))
    torch.testing.assert_close(red, again, rtol=0, atol=0)


@pytest.mark.parametrize("horizon", [30, 15, 2])
@pytest.mark.parametrize("beta", [0.0, 1.0, 2.0])
def test_coloured_noise_has_the_power_spectrum_its_exponent_sets_at_every_frequency(beta, horizon):
    """The mean power of each Fourier coefficient of the noise, against 1/f^beta (f = 0 taking the
    lowest frequency's power): the real terms (the mean, an even horizon's Nyquist term) too."""
    noise = icem.coloured_noise(beta, (20000,), horizon, torch.Generator().manual_seed(1))
    power = (torch.fft.rfft(noise).abs() ** 2).mean(dim=0)
    frequencies = torch.fft.rfftfreq(horizon)
    frequencies[0] = frequencies[1]
    expected = frequencies ** -beta
    torch.testing.assert_close(power / power[1:].sum(), expected / expected[1:].sum(), rtol=0.05, atol=0)
    assert abs(float(noise.var()) - 1.0) < 0.03


def test_white_coloured_noise_is_uncorrelated_in_time():
    noise = icem.coloured_noise(0.0, (20000,), 12, torch.Generator().manual_seed(2))
    covariance = noise.T @ noise / len(noise)
    torch.testing.assert_close(covariance, torch.eye(12), atol=0.04, rtol=0)


def test_icems_samples_are_coloured_along_the_horizon_not_across_actions():
    config = planner(**{**ICEM.__dict__, "horizon": 30})
    noise = icem._noise(config, 2, 3000, (30, 4), generators([0, 1]), torch.float32)  # (N, P, H, A)
    assert noise.shape == (2, 3000, 30, 4)
    along_time = float((noise[:, :, 1:] * noise[:, :, :-1]).mean())
    across_actions = float((noise[..., 1:] * noise[..., :-1]).mean())
    assert along_time > 0.5 and abs(across_actions) < 0.03


def test_icem_executes_the_best_sequence_of_any_iteration():
    """An objective that rates every later call 100 lower: the best sequence seen is the first
    iteration's best sample, though the last iteration's elites are better by the quadratic."""
    targets = torch.full((1, 4, 2), 0.5)
    calls = []

    def objective(actions):
        calls.append(actions)
        return quadratic(targets)(actions) - 100 * (len(calls) - 1)
    result = icem.optimize(objective, torch.zeros(1, 4, 2), ICEM, generators([0]))
    first = calls[0][0, quadratic(targets)(calls[0]).argmax()]
    torch.testing.assert_close(result.best[0], first, rtol=0, atol=0)
    assert float(quadratic(targets)(result.elites[:, :1])) > float(quadratic(targets)(first[None, None]))


def test_icem_mpc_hands_the_next_step_its_elites_shifted(monkeypatch):
    settings = [{"mass": 1.0, "length": 1.0}]
    calls = []
    optimize_icem = icem.optimize

    def recorded(objective, mean, config, generators, previous_elites=None, **bounds):
        result = optimize_icem(objective, mean, config, generators, previous_elites, **bounds)
        calls.append((previous_elites, result.elites))
        return result
    monkeypatch.setattr(icem, "optimize", recorded)
    mpc = MPC(true_objective_factory("pendulum", settings),
              planner(kind="icem", horizon=10, population=30, elites=6, iterations=2), 1)
    mpc.reset([0])
    env = envs.make("pendulum", settings[0], seed=0)
    obs = torch.as_tensor(env.reset(seed=0)[0], dtype=torch.float32)[None]
    for _ in range(2):
        mpc.act(obs, torch.zeros(1, 10, 4), torch.zeros(1, 2))
    assert calls[0][0] is None  # an episode's first step carries nothing
    handed, elites = calls[1][0], calls[0][1]
    torch.testing.assert_close(handed[:, :, :-1], elites[:, :, 1:], rtol=0, atol=0)
    assert (handed[:, :, -1] == 0).all()


def test_icem_options_out_of_range_are_refused():
    with pytest.raises(ValueError, match="planner.keep_elites: 1.5 is not a fraction"):
        planner(**{**ICEM.__dict__, "keep_elites": 1.5})
    with pytest.raises(ValueError, match="planner.population_decay: 0.8 is under 1"):
        planner(**{**ICEM.__dict__, "population_decay": 0.8})
    with pytest.raises(ValueError, match="planner.noise_beta: -1.0 is negative"):
        planner(**{**ICEM.__dict__, "noise_beta": -1.0})


def test_icem_option_ranges_are_the_config_schemas():
    """CEMConfig states iCEM's ranges for whoever builds one directly (the benchmarks); the schema
    states them for a config: a value at each of the schema's bounds is accepted, one past it refused."""
    from hpm.config import config_schema

    options = config_schema()["properties"]["planner"]["properties"]
    for name in ("keep_elites", "population_decay", "noise_beta"):
        for key, step in (("minimum", -0.01), ("maximum", 0.01)):
            if key in options[name]:
                planner(**{**ICEM.__dict__, name: options[name][key]})
                with pytest.raises(ValueError, match=f"planner.{name}: "):
                    planner(**{**ICEM.__dict__, name: options[name][key] + step})


def test_batched_icem_equals_separate_calls():
    targets = torch.randn(3, 4, 2, generator=torch.Generator().manual_seed(3)).clamp(-0.9, 0.9)
    seeds = [10, 11, 12]
    batched = icem.optimize(quadratic(targets), torch.zeros(3, 4, 2), ICEM, generators(seeds))
    for i in range(3):
        alone = icem.optimize(quadratic(targets[i:i + 1]), torch.zeros(1, 4, 2), ICEM, generators([seeds[i]]))
        torch.testing.assert_close(alone.best[0], batched.best[i], rtol=0, atol=0)


def test_icem_mpc_executes_the_best_sequence_and_carries_its_elites():
    settings = [{"mass": 1.0, "length": 1.0}]
    config = planner(kind="icem", horizon=10, population=30, elites=6, iterations=2)
    mpc = MPC(true_objective_factory("pendulum", settings), config, 1)
    mpc.reset([0])
    env = envs.make("pendulum", settings[0], seed=0)
    obs = torch.as_tensor(env.reset(seed=0)[0], dtype=torch.float32)[None]
    action = mpc.act(obs, torch.zeros(1, 10, 4), torch.zeros(1, 2))
    torch.testing.assert_close(action, mpc.plan[:, 0])  # the best sequence's first action, not the mean's
    assert mpc.elites.shape == (1, 6, 10, 1)
    assert (mpc.elites[:, :, -1] == 0).all()  # shifted one step on, a 0 appended


def test_icem_mpc_executes_the_mean_where_asked_from_the_same_search():
    settings = [{"mass": 1.0, "length": 1.0}]
    env = envs.make("pendulum", settings[0], seed=0)
    obs = torch.as_tensor(env.reset(seed=0)[0], dtype=torch.float32)[None]
    runs = {}
    for execute in ("best", "mean"):
        mpc = MPC(true_objective_factory("pendulum", settings),
                  planner(kind="icem", horizon=10, population=30, elites=6, iterations=2, execute=execute), 1)
        mpc.reset([0])
        runs[execute] = (mpc.act(obs, torch.zeros(1, 10, 4), torch.zeros(1, 2)), mpc)
    best, mean = runs["best"][1], runs["mean"][1]
    torch.testing.assert_close(mean.elites, best.elites, rtol=0, atol=0)  # the same search either way
    torch.testing.assert_close(mean.solution, best.solution, rtol=0, atol=0)
    # executed: the mean (whose shift is the next warm start), not the best sequence
    torch.testing.assert_close(mean.plan[:, 1:], mean.solution[:, :-1], rtol=0, atol=0)
    torch.testing.assert_close(runs["mean"][0], mean.plan[:, 0])
    assert not torch.equal(best.plan, mean.plan)


PLANNER = planner(horizon=20, population=100, elites=20, iterations=3)


def test_batched_mpc_episodes_equal_separate_ones():
    settings = [{"mass": 0.8, "length": 0.8}, {"mass": 1.2, "length": 1.2}]
    seeds = [5, 6]
    together = run_episodes(make_envs("pendulum", settings, 15),
                            MPC(true_objective_factory("pendulum", settings), PLANNER, 1), seeds, 10)
    for i in range(2):
        alone = run_episodes(make_envs("pendulum", settings[i:i + 1], 15),
                             MPC(true_objective_factory("pendulum", settings[i:i + 1]), PLANNER, 1), seeds[i:i + 1], 10)
        np.testing.assert_allclose(alone[0].actions, together[i].actions, atol=1e-6)


def test_true_pendulum_step_matches_the_env():
    setting = {"mass": 1.3, "length": 0.7}
    env = envs.make("pendulum", setting, seed=0)
    obs, _ = env.reset()
    factors = {k: torch.tensor(v, dtype=torch.float64) for k, v in setting.items()}
    for action in np.random.default_rng(0).uniform(-1.2, 1.2, size=(50, 1)):
        next_obs, *_ = env.step(action)
        predicted = envs.env_class("pendulum").true_step(torch.from_numpy(obs), torch.from_numpy(action), factors)
        np.testing.assert_allclose(predicted.numpy(), next_obs, atol=1e-9)
        obs = next_obs


def random_action_returns(name, settings, seeds, steps):
    """Return of uniform random actions over `steps` steps, per (setting, seed)."""
    returns = []
    for setting, seed in zip(settings, seeds, strict=True):
        env = envs.make(name, setting, seed=seed)
        env.reset()
        rng = np.random.default_rng(seed)
        returns.append(sum(env.step(rng.uniform(-1, 1, env.action_space.shape))[1] for _ in range(steps)))
    return returns


@pytest.mark.parametrize("config", [PLANNER, planner(kind="icem", horizon=20, population=25, elites=5, iterations=3)],
                         ids=["cem", "icem with a quarter of the population"])
def test_true_dynamics_planner_swings_the_pendulum_up(config):
    settings = [{"mass": 1.0, "length": 1.0}, {"mass": 0.8, "length": 0.8}]
    seeds = [0, 1]
    planned = run_episodes(make_envs("pendulum", settings, 200),
                           MPC(true_objective_factory("pendulum", settings), config, 1), seeds, 10)
    random_returns = random_action_returns("pendulum", settings, seeds, 200)
    planned_returns = [e.rewards.sum() for e in planned]
    assert np.mean(random_returns) < -900  # hanging and flailing
    assert min(planned_returns) > -600 and np.mean(planned_returns) > np.mean(random_returns) + 600
    # upright at the end: cos(theta) close to 1
    assert all(e.next_observations[-1, 0] > 0.95 for e in planned)


def test_pendulum_planner_sees_the_state_its_last_action_leads_to():
    """Pendulum-v1 charges a step's cost on the state before it: summed as is, a horizon-1 plan
    would only weigh the torque and pick 0. The planner's reward (docs/environments.md) charges the
    next state, so from just right of upright it pushes back (negative torque)."""
    settings = [{"mass": 1.0, "length": 1.0}]
    obs = torch.tensor([[np.cos(0.3), np.sin(0.3), 0.0]])
    objective = true_objective_factory("pendulum", settings)(obs, None, None, None)
    candidates = torch.tensor([-1.0, 0.0, 1.0]).reshape(1, 3, 1, 1)
    planned = objective(candidates)[0]
    assert planned.argmax() == 0 and planned[0] > planned[1] > planned[2]
    cls = envs.env_class("pendulum")
    next_obs = cls.true_step(obs.expand(3, 3), candidates[0, :, 0], {"mass": 1.0, "length": 1.0})
    exact = cls.reward(obs.expand(3, 3), candidates[0, :, 0], next_obs)
    assert exact.argmax() == 1  # the exact one-step return prefers no torque
    # over a horizon the two differ by the first state's cost (the same for every plan) and the last state's
    torch.testing.assert_close(planned - exact, cls.reward(next_obs, candidates[0, :, 0] * 0, next_obs)
                               - cls.reward(obs, torch.zeros(1, 1), obs))


MUJOCO_ENVS = ["halfcheetah", "hopper", "swimmer", "ant", "slim_humanoid"]


@pytest.mark.parametrize("name", MUJOCO_ENVS)
def test_simulator_rollout_gives_the_envs_own_steps(name):
    """true_dynamics in a MuJoCo env: the state rebuilt from the observation, rolled out in one
    batched call, lands where the env's own steps land, in a perturbed setting."""
    from hpm.planning.rollouts import SimulatorRollout

    cls = envs.env_class(name)
    setting = {p: 1.3 for p in cls.parameters}
    env = envs.make(name, setting, episode_length=100)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
    plans = rng.uniform(-1.2, 1.2, (3, 4) + env.action_space.shape)  # 3 candidates of 4 steps, some clipped
    returns, observed = [], []
    for plan in plans:
        replay = envs.make(name, setting, episode_length=100)
        replay.reset(seed=1)
        replay.base.set_state(env.base.data.qpos, env.base.data.qvel)  # env's state, with x and y
        steps = [replay.step(a) for a in plan]
        returns.append(sum(s[1] for s in steps))
        observed.append([s[0] for s in steps])
    rollout = SimulatorRollout([envs.make(name, setting)], cls.reward)
    simulated = rollout.returns(torch.tensor(obs)[None], torch.tensor(plans)[None])
    # Ant-v5's and Humanoid-v5's x-velocity lags a physics sub-step (hpm.envs.locomotion: observations)
    exact = name not in ("ant", "slim_humanoid")
    np.testing.assert_allclose(simulated[0].numpy(), returns, atol=1e-9 if exact else 0.02)
    next_obs, diverged = rollout.next_observations(obs[None], plans[None])
    np.testing.assert_allclose(next_obs[0, :, :, 1:], np.array(observed)[:, :, 1:], atol=1e-9)  # the states: exact
    np.testing.assert_allclose(next_obs[0, :, :, 0], np.array(observed)[:, :, 0], atol=1e-9 if exact else 0.02)
    assert not diverged.any()
    sim_env = envs.make(name, setting)
    start = sim_env.simulator_states(obs[None])
    np.testing.assert_allclose(sim_env.observations(start, start)[0, 1:], obs[1:], atol=1e-12)  # state <-> obs


def test_simulator_rollout_ranks_diverging_candidates_last_on_any_thread_count():
    from hpm.planning.rollouts import SimulatorRollout

    setting = {"mass": 0.2, "damping": 0.2}
    obs, _ = envs.make("halfcheetah", setting).reset(seed=0)
    rollout = SimulatorRollout([envs.make("halfcheetah", setting)], envs.env_class("halfcheetah").reward)
    actions = torch.rand(1, 4, 5, 6, generator=torch.Generator().manual_seed(0)) * 2 - 1
    calm = rollout.returns(torch.tensor(obs)[None], actions)
    two_threads = SimulatorRollout([envs.make("halfcheetah", setting)], envs.env_class("halfcheetah").reward, threads=2)
    assert torch.equal(two_threads.returns(torch.tensor(obs)[None], actions), calm)  # one MjData per thread
    pair = [envs.make("halfcheetah", setting), envs.make("halfcheetah", {"mass": 1.0, "damping": 1.0})]
    both = torch.tensor(np.stack([obs, obs]))
    at_once = SimulatorRollout(pair, envs.env_class("halfcheetah").reward).returns(both, actions.expand(2, -1, -1, -1))
    one_env_per_call = SimulatorRollout(pair, envs.env_class("halfcheetah").reward, rollouts_per_call=4)
    assert torch.equal(one_env_per_call.returns(both, actions.expand(2, -1, -1, -1)), at_once)
    assert torch.equal(at_once[0], calm[0]) and not torch.equal(at_once[1], at_once[0])  # each env its own setting
    exploding = obs.copy()
    exploding[9:] = 1e4  # joint velocities no step survives: MuJoCo resets the simulation
    assert torch.isfinite(calm).all() and (rollout.returns(torch.tensor(exploding)[None], actions) == -torch.inf).all()


def test_true_dynamics_planner_runs_the_halfcheetah_forward():
    settings = [{"mass": 1.0, "damping": 1.0}, {"mass": 1.5, "damping": 0.5}]
    seeds = [0, 1]
    cem = planner(horizon=10, population=50, elites=10, iterations=3)
    planned = run_episodes(make_envs("halfcheetah", settings, 30),
                           MPC(true_objective_factory("halfcheetah", settings), cem, 6), seeds, 10)
    random_returns = random_action_returns("halfcheetah", settings, seeds, 30)
    planned_returns = [e.rewards.sum() for e in planned]
    # about 60 against -8 to -17 over 30 steps: it runs forward, random actions flail
    assert min(planned_returns) > max(random_returns) + 30, (planned_returns, random_returns)


def untrained_world(obs_dim, act_dim):
    from hpm.methods import Dims
    from hpm.world import WorldModel

    torch.manual_seed(0)
    return WorldModel(Dims(obs_dim, act_dim, 2, 10), "context", {"context_dim": 4},
                      dynamics(hidden=32, layers=2, ensemble_size=2, probabilistic=True))


@pytest.mark.parametrize("rows_per_pass", [0, 1])
def test_batched_model_planning_equals_separate(rows_per_pass):
    # The model samples from its Gaussian heads; env i's noise comes from its own generator,
    # so planning it alone or beside others gives the same actions (rows_per_pass=1: one env
    # per forward pass; 0: all envs in one pass, equal up to float rounding of larger matmuls).
    from hpm.planning.mpc import ModelObjectiveFactory

    world = untrained_world(18, 6)
    settings = [{"mass": 0.8, "damping": 0.8}, {"mass": 1.2, "damping": 1.2}, {"mass": 1.0, "damping": 1.0}]
    seeds = [3, 4, 5]
    cem = planner(horizon=5, population=30, elites=6, iterations=2)

    def plan(indices):
        policy = MPC(ModelObjectiveFactory(world, "halfcheetah", 4, rows_per_pass), cem, 6)
        return run_episodes(make_envs("halfcheetah", [settings[i] for i in indices], 6), policy,
                            [seeds[i] for i in indices], 10)

    together = plan([0, 1, 2])
    for i in range(3):
        alone = plan([i])[0]
        if rows_per_pass:
            np.testing.assert_array_equal(alone.actions, together[i].actions)
        else:
            np.testing.assert_allclose(alone.actions, together[i].actions, atol=1e-5)
