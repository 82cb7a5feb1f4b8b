"""The paper's methods: each loss on small inputs whose value is known, gradients reaching
what each term should train, TMCL's head choices, and training through the loop."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import torch
import torch.nn.functional as F
from paper_config import dynamics, training

import hpm.training.loop as loop
from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.evaluation.clustering import cluster_scores
from hpm.interaction import collect_random_episodes
from hpm.methods import Batch, Dims
from hpm.methods.hpm import environment_prototypes
from hpm.methods.relational import RelationHead, direct_effect_distance, relational_loss, similarity
from hpm.models.dynamics import DynamicsModel
from hpm.world import WorldModel
from tests.test_models_and_training import tiny_config

OBS, ACT, K = 3, 1, 4
DIMS = Dims(OBS, ACT, 2, K, num_trajectories=6)
SMALL = dynamics(hidden=16, layers=2, ensemble_size=2)


def random_batch(seed=0, members=2, segments=6, steps=3, trajectories=3):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(members, segments, steps, OBS, generator=g)
    actions = torch.rand(members, segments, steps, ACT, generator=g) * 2 - 1
    return Batch(obs=obs, actions=actions, next_obs=obs + 0.1 * torch.randn(obs.shape, generator=g),
                 histories=torch.randn(members, segments, K, OBS + ACT, generator=g),
                 log_factors=torch.zeros(members, segments, 2),
                 trajectory=torch.arange(segments).remainder(trajectories).expand(members, segments).clone())


def world(kind, **options):
    torch.manual_seed(0)
    return WorldModel(DIMS, kind, options, SMALL)


# --- the relational loss (Eq. 3) --------------------------------------------------------

def test_relational_loss_with_w_0_or_1_is_plain_binary_cross_entropy():
    logits = torch.tensor([[2.0, -1.0, 0.5], [0.3, 1.5, -2.0]])
    positive = torch.tensor([[1, 0, 0], [0, 1, 0]])
    bce = F.binary_cross_entropy_with_logits(logits, positive.float())
    assert torch.isclose(relational_loss(logits, positive, torch.zeros(2, 3)), bce)
    # w = 1: every negative counts as a positive, so the target is 1 everywhere
    all_positive = F.binary_cross_entropy_with_logits(logits, torch.ones(2, 3))
    assert torch.isclose(relational_loss(logits, positive, torch.ones(2, 3)), all_positive)
    # by hand for one pair: y = 0, w = 0.25, h = sigmoid(-1)
    h = 1 / (1 + math.exp(1.0))
    expected = -(0.25 * math.log(h) + 0.75 * math.log(1 - h))
    single = relational_loss(torch.tensor([[-1.0]]), torch.tensor([[0]]), torch.tensor([[0.25]]))
    assert math.isclose(float(single), expected, rel_tol=1e-6)


def test_relational_loss_mask_leaves_out_pairs():
    logits = torch.tensor([[5.0, -3.0], [1.0, 2.0]])
    positive = torch.eye(2, dtype=torch.long)
    include = torch.tensor([[False, True], [True, False]])
    expected = F.binary_cross_entropy_with_logits(torch.tensor([-3.0, 1.0]), torch.zeros(2))
    assert torch.isclose(relational_loss(logits, positive, torch.zeros(2, 2), include), expected)


# --- environment prototypes (Eq. 1) ------------------------------------------------------

@pytest.mark.parametrize("hidden", [[], [8]])
def test_relation_head_scores_every_pair_as_its_net_on_the_concatenated_pair(hidden):
    torch.manual_seed(0)
    head = RelationHead(3, hidden)
    queries, keys = torch.randn(5, 3), torch.randn(4, 3)
    logits = head(queries, keys)
    for i in range(5):
        for j in range(4):
            assert torch.allclose(logits[i, j], head.net(torch.cat([queries[i], keys[j]]))[0], atol=1e-6)


def test_environment_prototypes_are_the_mean_of_the_top_k_rows():
    prototypes = torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0], [4.0, 4.0]])
    w = torch.tensor([[1.0, 0.9, 0.1, 0.5],
                      [0.9, 1.0, 0.2, 0.3],
                      [0.1, 0.2, 1.0, 0.8],
                      [0.5, 0.3, 0.8, 1.0]])
    two = environment_prototypes(prototypes, w, 2)
    assert torch.allclose(two, torch.tensor([[0.5, 0.0], [0.5, 0.0], [2.0, 3.0], [2.0, 3.0]]))
    three = environment_prototypes(prototypes, w, 3)
    assert torch.allclose(three[0], prototypes[[0, 1, 3]].mean(0))
    assert torch.allclose(three[2], prototypes[[2, 3, 1]].mean(0))
    # k larger than the prototypes present: the mean of all of them
    assert torch.allclose(environment_prototypes(prototypes, w, 10), prototypes.mean(0).expand(4, 2))


def test_k_equal_1_gives_the_trajectory_prototypes_even_when_others_look_closer():
    prototypes = torch.randn(5, 3)
    w = torch.rand(5, 5) + 2.0  # off-diagonal similarities above the diagonal's
    w.fill_diagonal_(0.0)
    assert torch.equal(environment_prototypes(prototypes, w, 1), prototypes)


# --- the controlled direct effect (Eq. 2, A.6) -----------------------------------------

def test_direct_effect_is_zero_for_identical_contexts_and_grows_with_their_effect():
    torch.manual_seed(0)
    dynamics = DynamicsModel(OBS, ACT, 2, SMALL)
    obs, actions = torch.randn(16, OBS), torch.rand(16, ACT)
    base = torch.tensor([0.3, -0.2])
    contexts = torch.stack([base, base, base + torch.tensor([0.1, 0.0]), base + torch.tensor([1.0, 0.0])])
    with torch.no_grad():
        d = direct_effect_distance(dynamics, obs, actions, contexts)
    assert d.shape == (4, 4)
    assert float(d[0, 1]) == pytest.approx(0.0, abs=1e-6)
    assert torch.allclose(d, d.T)
    assert 0 < float(d[0, 2]) < float(d[0, 3])
    # by hand: the mean absolute difference of the members' means, over (s, a) and state dims
    with torch.no_grad():
        means = [dynamics(obs[None].expand(2, -1, -1), actions[None].expand(2, -1, -1),
                          c.expand(2, 16, 2))[0] for c in (contexts[0], contexts[3])]
    assert float(d[0, 3]) == pytest.approx(float((means[0] - means[1]).abs().mean()), rel=1e-5)


def test_similarity_over_all_pairs_scales_by_the_whole_matrixs_population_std():
    d = torch.tensor([[0.0, 1.0, 3.0], [1.0, 0.0, 2.0], [3.0, 2.0, 0.0]])
    std = float(np.std(d.numpy()))  # nine entries, the zeros included, divided by 9
    w = similarity(d, 0.6, over_all_pairs=True)
    assert float(w[0, 2]) == pytest.approx(math.exp(-3.0 / (std + 1e-6) / 0.6), rel=1e-6)
    assert float(w[0, 2]) != pytest.approx(float(similarity(d, 0.6)[0, 2]), rel=1e-3)


def test_a_context_the_model_ignores_has_no_direct_effect():
    dynamics = DynamicsModel(OBS, ACT, 2, SMALL)
    with torch.no_grad():  # zero the first layer's weights on the context inputs
        dynamics.net.layers[0].weight[:, OBS + ACT:] = 0
    with torch.no_grad():
        d = direct_effect_distance(dynamics, torch.randn(8, OBS), torch.rand(8, ACT), torch.randn(5, 2))
    assert float(d.max()) == pytest.approx(0.0, abs=1e-6)


def test_similarity_is_one_for_zero_distance_and_falls_with_distance():
    d = torch.tensor([[0.0, 1.0, 3.0], [1.0, 0.0, 2.0], [3.0, 2.0, 0.0]])
    w = similarity(d, beta=0.6)
    assert torch.allclose(w.diagonal(), torch.ones(3))
    assert 1 > float(w[0, 1]) > float(w[1, 2]) > float(w[0, 2]) > 0
    assert torch.allclose(similarity(10 * d, 0.6), w)  # scale-free: d is in units of its std


# --- gradients: every term trains what it should ---------------------------------------

def grads_of(term, *modules):
    for p in (p for m in modules for p in m.parameters()):
        p.grad = None
    term.backward(retain_graph=True)
    return [sum(float(p.grad.abs().sum()) for p in m.parameters() if p.grad is not None) for m in modules]


def test_every_hpm_term_reaches_the_encoder_and_prototypes_get_prediction_gradient():
    w = world("hpm", top_k=2, relation_samples=12, intervention_samples=8)
    losses = w.method.loss(w.dynamics, random_batch())
    assert set(losses) == {"total", "prediction", "prototype_prediction", "relation_trajectory",
                           "relation_environment", "relation_z"}
    for name in ("prediction", "relation_trajectory", "relation_environment", "relation_z"):
        assert grads_of(losses[name], w.method.encoder)[0] > 0, name
    assert grads_of(losses["prototype_prediction"], w.method.encoder)[0] == 0
    (proto_grad,) = grads_of(losses["prototype_prediction"], w.method)  # the prototypes are the method's leaf
    assert float(w.method.trajectory_prototypes.grad.abs().sum()) > 0 and proto_grad > 0
    # only the batch's trajectories' prototypes are trained
    assert float(w.method.trajectory_prototypes.grad[3:].abs().sum()) == 0
    for name in ("relation_trajectory", "relation_environment", "relation_z"):
        assert grads_of(losses[name], w.method.relation_head)[0] > 0, name


@pytest.mark.parametrize("similarity_name", ["cde", "euclidean"])
def test_hpm_total_is_the_weighted_sum_of_its_terms(similarity_name):
    w = world("hpm", similarity=similarity_name, relation_weight=0.5, prototype_prediction_weight=2.0,
              relation_samples=12)
    losses = w.method.loss(w.dynamics, random_batch(1))
    expected = (losses["prediction"] + 2.0 * losses["prototype_prediction"]
                + 0.5 * (losses["relation_trajectory"] + losses["relation_environment"] + losses["relation_z"]))
    assert torch.isclose(losses["total"], expected)


def test_ria_terms_reach_the_encoder_and_its_backward_model():
    w = world("ria", relation_samples=12, intervention_samples=8)
    losses = w.method.loss(w.dynamics, random_batch())
    for name in ("prediction", "backward", "relation", "intervention"):
        assert grads_of(losses[name], w.method.encoder)[0] > 0, name
    assert float(losses["intervention"].detach()) > 0
    # the intervention distance counts the backward model's direct effect too
    assert grads_of(losses["intervention"], w.method.backward_model)[0] > 0
    expected = (losses["prediction"] + 0.5 * losses["backward"] + losses["relation"] + losses["intervention"])
    assert torch.isclose(losses["total"], expected)


def test_ria_upstream_pairwise_terms_are_scaled_as_rias_code():
    """pairwise_terms: upstream. The intervention loss is E x the mean over all M x M pairs of
    (d_fwd + 0.5 d_bwd) x the same-trajectory mask; the relational loss E x the mean over all
    pairs, itself included, with w from (d_fwd + d_bwd) / 2 over the whole matrix's std."""
    w = world("ria", relation_samples=12, intervention_samples=8, pairwise_terms="upstream")
    batch = random_batch()  # 2 members x 6 segments of 3 steps, 3 trajectories
    losses = w.method.loss(w.dynamics, batch)
    z = w.method.context(batch.histories, batch.log_factors)
    queries, labels = z.flatten(0, 1)[:12], batch.trajectory.flatten()[:12]
    # 8 of the batch's 36 transitions, spread evenly: steps 0, 5, 10, ..., 35
    index = torch.tensor([0, 5, 10, 15, 20, 25, 30, 35])
    obs, actions, next_obs = (x.flatten(0, 2)[index] for x in (batch.obs, batch.actions, batch.next_obs))
    forward = direct_effect_distance(w.dynamics, obs, actions, queries)
    backward = direct_effect_distance(w.method.backward_model, next_obs, actions, queries)
    same = (labels[:, None] == labels[None]).float()
    expected = 2 * ((forward + 0.5 * backward) * same).mean()
    assert torch.isclose(losses["intervention"], expected, rtol=1e-5)
    weights = similarity((forward + backward) / 2, 0.6, over_all_pairs=True)
    relation = 2 * relational_loss(w.method.relation_head(queries, queries), same.bool(), weights)
    assert torch.isclose(losses["relation"], relation, rtol=1e-5)
    assert torch.isclose(losses["total"], losses["prediction"] + 0.5 * losses["backward"] + relation + expected,
                         rtol=1e-5)
    # the project's form of the same batch differs: the same-trajectory pairs' mean, not E x all pairs'
    project = world("ria", relation_samples=12, intervention_samples=8).method.loss(w.dynamics, batch)
    assert not torch.isclose(project["intervention"], losses["intervention"], rtol=1e-2)
    assert world("ria").method.options["pairwise_terms"] == "project"  # a spec without it reads the default
    assert grads_of(losses["intervention"], w.method.encoder, w.method.backward_model)[0] > 0


def test_hpm_counts_the_log_variance_bound_once():
    w = world("hpm", relation_samples=12, relation_weight=0.0)
    batch = random_batch()
    losses = w.method.loss(w.dynamics, batch)
    z_free = w.method.prediction_loss(w.dynamics, batch, w.method.trajectory_prototypes[batch.trajectory], bound=False)
    assert torch.isclose(losses["prototype_prediction"], z_free)
    with_bound = w.method.prediction_loss(w.dynamics, batch, w.method.trajectory_prototypes[batch.trajectory])
    assert torch.isclose(with_bound - z_free, w.dynamics.bound_penalty())


def test_hpm_environment_prototypes_come_from_every_trajectory_so_far():
    """A batch with one trajectory per environment still merges it with its similar
    trajectories outside the batch: their prototypes get the environment term's gradient."""
    w = world("hpm", top_k=2, relation_samples=12, similarity="euclidean")
    with torch.no_grad():  # prototypes 0-2 near each other, 3-5 far away
        w.method.trajectory_prototypes.copy_(torch.cat([torch.zeros(3, 10), 5 * torch.ones(3, 10)])
                                             + 0.01 * torch.randn(6, 10))
    data = TransitionSet.from_episodes([collect_random_episodes("pendulum", "train", {"mass": 1.0, "length": 1.0},
                                                                6, 12, 0)], K)
    w.method.prepare_fit(0, data)
    batch = random_batch(trajectories=1)  # trajectory 0 only
    losses = w.method.loss(w.dynamics, batch)
    w.method.trajectory_prototypes.grad = None
    losses["relation_environment"].backward()
    grad = w.method.trajectory_prototypes.grad.abs().sum(1)
    assert float(grad[0]) > 0
    assert float(grad[1:3].sum()) > 0  # its nearest neighbour (1 or 2) is in its environment prototype
    assert float(grad[3:].sum()) == 0


def count_distance_calls(method):
    calls = []
    measure = method.prototype_distance

    def counted(*args):
        calls.append(len(args[1]))
        return measure(*args)

    method.prototype_distance = counted
    return calls


def test_hpm_similarity_refresh_gives_the_per_step_losses_at_a_fresh_step_and_reuses_them_between():
    every_step, refreshed = world("hpm", top_k=2, relation_samples=12), world("hpm", top_k=2, relation_samples=12,
                                                                              similarity_refresh=3)
    batch = random_batch()
    exact = every_step.method.loss(every_step.dynamics, batch)
    calls = count_distance_calls(refreshed.method)
    fresh = refreshed.method.loss(refreshed.dynamics, batch)
    for name in exact:  # at a refresh the cached weights are the per-step ones
        assert torch.allclose(fresh[name], exact[name], rtol=1e-5, atol=1e-7), name
    assert calls == [6, 6]  # the pool's 6 trajectory prototypes, then their 6 environment prototypes
    for _ in range(2):
        refreshed.method.loss(refreshed.dynamics, random_batch(seed=1))
    assert calls == [6, 6]  # steps 2 and 3 reuse them
    refreshed.method.loss(refreshed.dynamics, batch)
    assert calls == [6, 6, 6, 6]  # step 4 recomputes
    data = TransitionSet.from_episodes([collect_random_episodes("pendulum", "train", {"mass": 1.0, "length": 1.0},
                                                                6, 12, 0)], K)
    refreshed.method.prepare_fit(1, data)  # a new fit starts afresh
    refreshed.method.loss(refreshed.dynamics, batch)
    assert len(calls) == 6


def test_hpm_similarity_refresh_between_steps_keeps_the_stale_weights():
    def sharp_world(**options):  # a relational head far from 0 logits, where every target gives BCE ln 2
        w = world("hpm", top_k=2, relation_samples=12, **options)
        with torch.no_grad():
            for p in w.method.relation_head.parameters():
                p.mul_(20.0)
        return w

    def swap_prototypes(w):  # 0 takes 3's place: the pairs that are similar change
        with torch.no_grad():
            w.method.trajectory_prototypes.copy_(w.method.trajectory_prototypes[[3, 1, 2, 0, 4, 5]])

    batch = random_batch()
    refreshed, exact = sharp_world(similarity_refresh=5), sharp_world()
    refreshed.method.loss(refreshed.dynamics, batch)
    swap_prototypes(refreshed)
    swap_prototypes(exact)
    stale, moved = refreshed.method.loss(refreshed.dynamics, batch), exact.method.loss(exact.dynamics, batch)
    # the prediction terms follow the moved prototypes at once, the similarity targets wait
    assert torch.allclose(stale["prototype_prediction"], moved["prototype_prediction"])
    assert not torch.allclose(stale["relation_trajectory"], moved["relation_trajectory"], rtol=1e-3)


def test_cadm_backward_model_is_trained_with_the_encoder():
    w = world("cadm")
    losses = w.method.loss(w.dynamics, random_batch())
    encoder, backward = grads_of(losses["backward"], w.method.encoder, w.method.backward_model)
    assert encoder > 0 and backward > 0
    assert torch.isclose(losses["total"], losses["prediction"] + 0.5 * losses["backward"])
    assert grads_of(losses["prediction"], w.method.backward_model)[0] == 0


# --- TMCL -------------------------------------------------------------------------------

def tmcl_world_with_known_heads():
    """Head h predicts the normalised delta h (constant), whatever the input: the last
    layer's weights are zero and its biases set per head."""
    w = world("tmcl", heads=3, warmup_iterations=0)
    d = w.dynamics
    with torch.no_grad():
        last = d.net.layers[-1]
        last.weight.zero_()
        bias = torch.zeros(3, d.out_per_head)
        for h in range(3):
            bias[h, :OBS] = float(h)      # mean
            bias[h, OBS:] = 0.0           # log-variance
        last.bias.copy_(bias.flatten().expand_as(last.bias))
    return w


def test_tmcl_trains_only_each_segments_lowest_loss_head():
    w = tmcl_world_with_known_heads()
    batch = random_batch(members=2, segments=3, steps=2)
    # delta = segment index
    batch.next_obs = batch.obs + torch.tensor([0.0, 1.0, 2.0])[None, :, None, None].expand(2, 3, 2, OBS)
    w.method.prepare_fit(5, None)
    loss = w.method.loss(w.dynamics, batch)["total"]
    w.dynamics.zero_grad()
    loss.backward()
    bias_grad = w.dynamics.net.layers[-1].bias.grad.reshape(2, 3, -1)  # (members, heads, out)
    # segment s has delta s, so head s wins it: every head gets a gradient from its own segment
    # only, and that gradient is zero in the mean (the head's prediction is exact)
    assert torch.allclose(bias_grad[..., :OBS], torch.zeros(2, 3, OBS), atol=1e-6)
    # with segments 0 and 1 only, head 2 wins nothing and gets no gradient at all
    batch.next_obs = batch.obs + torch.tensor([0.0, 1.0, 1.0])[None, :, None, None].expand(2, 3, 2, OBS)
    w.dynamics.zero_grad()
    w.method.loss(w.dynamics, batch)["total"].backward()
    grad = w.dynamics.net.layers[-1].bias.grad.reshape(2, 3, -1)
    assert float(grad[:, 2].abs().sum()) == 0
    assert float(grad[:, 1].abs().sum()) > 0  # head 1 learns segments 1 and 2 (log-variance)


def test_tmcl_warmup_trains_every_head():
    w = tmcl_world_with_known_heads()
    batch = random_batch(members=2, segments=3, steps=2)
    w.method.options["warmup_iterations"] = 1
    w.method.prepare_fit(0, None)
    w.dynamics.zero_grad()
    w.method.loss(w.dynamics, batch)["total"].backward()
    grad = w.dynamics.net.layers[-1].bias.grad.reshape(2, 3, -1)
    assert all(float(grad[:, h].abs().sum()) > 0 for h in range(3))


def test_tmcl_plans_with_the_head_that_fits_the_history():
    w = tmcl_world_with_known_heads()
    w.dynamics.delta_normalizer.std.fill_(1.0)
    n = 3
    obs = torch.randn(n, OBS)
    raw = torch.zeros(n, K, OBS + ACT)
    for i, delta in enumerate((0.0, 1.0, 2.0)):
        raw[i, 1:, :OBS] = delta  # the first history entry is padding
        raw[i, 1:, OBS:] = 0.5
    z = w.online_context(obs, raw, torch.zeros(n, 2))
    assert z.shape == (n, w.method.context_dim)
    assert torch.equal(z[:, -3:], torch.eye(3))
    # the dynamics model given this context predicts with the chosen head
    mean, _ = w.dynamics(obs[None].expand(2, -1, -1), torch.zeros(2, n, ACT), z[None].expand(2, -1, -1))
    assert torch.allclose(mean[0, :, 0], torch.tensor([0.0, 1.0, 2.0]))
    # the clustered embedding is the encoder's z alone
    assert w.embedding(obs, raw, torch.zeros(n, 2)).shape == (n, 10)


def test_tmcl_upstream_head_choice_picks_each_members_head_by_its_expected_raw_squared_error():
    """head_choice: upstream (T-MCL's select_best_head): member 0's head h predicts delta h and
    member 1's predicts 2 - h, so a history of deltas 0 picks head 0 for member 0 and head 2 for
    member 1; the context is one per member, and the model given it predicts with each member's head."""
    w = world("tmcl", heads=3, warmup_iterations=0, head_choice="upstream")
    d = w.dynamics
    with torch.no_grad():
        last = d.net.layers[-1]
        last.weight.zero_()
        bias = torch.zeros(2, 3, d.out_per_head)
        for h in range(3):
            bias[0, h, :OBS], bias[1, h, :OBS] = float(h), float(2 - h)
        last.bias.copy_(bias.reshape(2, 1, -1).expand_as(last.bias))
    d.delta_normalizer.std.fill_(1.0)
    n = 2
    obs, raw = torch.randn(n, OBS), torch.zeros(n, K, OBS + ACT)
    raw[0, 1:, :OBS], raw[1, 1:, :OBS] = 0.0, 2.0  # env 0's deltas are 0, env 1's 2 (first entry: padding)
    raw[:, 1:, OBS:] = 0.5
    context = w.online_context(obs, raw, torch.zeros(n, 2))
    assert context.shape == (n, 2, w.method.context_dim)
    heads = context[..., -3:].argmax(-1)  # (env, member)
    assert heads.tolist() == [[0, 2], [2, 0]]
    assert torch.equal(context[:, 0, :-3], context[:, 1, :-3])  # one z, the members' heads apart
    mean, _ = d(obs[None].expand(2, -1, -1), torch.zeros(2, n, ACT), context.transpose(0, 1))
    assert torch.allclose(mean[:, :, 0], torch.tensor([[0.0, 2.0], [0.0, 2.0]]))
    # the score counts the predicted variance too: equal means, the narrower head wins
    with torch.no_grad():
        bias[:, :, :OBS] = 1.0
        bias[:, 0, OBS:], bias[:, 1, OBS:], bias[:, 2, OBS:] = 0.0, -2.0, -1.0
        last.bias.copy_(bias.reshape(2, 1, -1).expand_as(last.bias))
    context = w.online_context(obs, raw, torch.zeros(n, 2))
    assert (context[..., -3:].argmax(-1) == 1).all()
    # in raw deltas: with delta stds (10, 1, 1), head 0 is 0.2 normalised off in dim 0 (2 raw) and
    # head 1 is 1 off in dim 1 (1 raw); in raw units head 1 is closer, in normalised ones head 0
    with torch.no_grad():
        d.delta_normalizer.std.copy_(torch.tensor([10.0, 1.0, 1.0]))
        raw[:, 1:, :OBS] = 0.0
        bias[:] = 0.0
        bias[:, :, OBS:] = -6.0
        bias[:, 0, 0], bias[:, 1, 1], bias[:, 2, 2] = 0.2, 1.0, 3.0
        last.bias.copy_(bias.reshape(2, 1, -1).expand_as(last.bias))
    assert (w.online_context(obs, raw, torch.zeros(n, 2))[..., -3:].argmax(-1) == 1).all()
    loss_choice = world("tmcl", heads=3)
    loss_choice.load_state_dict(w.state_dict())
    assert (loss_choice.online_context(obs, raw, torch.zeros(n, 2))[:, -3:].argmax(-1) == 0).all()
    # the default picks one head for every member
    assert world("tmcl", heads=3).online_context(obs, raw, torch.zeros(n, 2)).shape == (n, w.method.context_dim)


def test_a_per_member_context_plans_and_predicts_with_each_members_own():
    """A context (N, E, d), T-MCL's per-member head: the planner gives particle r member r % E's
    context, and the prediction errors step each member with its own (against a reference that
    runs each member's context through the model on its own)."""
    from hpm.evaluation.prediction import prediction_errors
    from hpm.planning.rollouts import ModelRollout

    w = world("tmcl", heads=3, warmup_iterations=0, head_choice="upstream")
    with torch.no_grad():  # member 0's head h moves the state by h / 10, member 1's by (2 - h) / 10
        last = w.dynamics.net.layers[-1]
        last.weight.mul_(0.01)
        bias = torch.zeros(2, 3, w.dynamics.out_per_head)
        for h in range(3):
            bias[0, h, :OBS], bias[1, h, :OBS] = h / 10, (2 - h) / 10
        last.bias.copy_(bias.reshape(2, 1, -1).expand_as(last.bias))
    episodes = collect_random_episodes("pendulum", "train", {"mass": 1.0, "length": 1.0}, 1, 12, 0)
    ts = TransitionSet.from_episodes([episodes], K)
    context = w.online_context(ts.observations, ts.histories, ts.log_factors)  # (N, E, d)
    heads = context[..., -3:].argmax(-1)
    assert (heads[:, 0] != heads[:, 1]).any()  # the members' heads differ somewhere
    rollout = ModelRollout(w.dynamics, lambda s, a, s_next: s_next[..., 0], 4)
    n, p = 5, 2
    member_rows = rollout._member_contexts(context[:n], n, p)  # (E, N * P * R/E, d)
    for m in range(2):
        assert torch.equal(member_rows[m].reshape(n, -1, context.shape[-1]),
                           context[:n, m, None].expand(n, p * 2, -1))
    rows = prediction_errors(w, [episodes], [1], K, torch.ones(OBS))
    with torch.no_grad():  # each member stepped with its own context, alone
        def member_step(m):
            return w.dynamics.predict_next(ts.observations[None].expand(2, -1, -1),
                                           ts.actions[None].expand(2, -1, -1),
                                           context[None, :, m].expand(2, -1, -1))[m]
        step = (member_step(0) + member_step(1)) / 2
        shared = w.dynamics.predict_next(ts.observations[None].expand(2, -1, -1),
                                         ts.actions[None].expand(2, -1, -1), context[None, :, 0].expand(2, -1, -1))
    assert rows[0]["mse"] == pytest.approx(float(((step - ts.next_observations) ** 2).mean()), rel=1e-5)
    shared = shared.mean(0)  # member 0's context for both: another error
    assert rows[0]["mse"] != pytest.approx(float(((shared - ts.next_observations) ** 2).mean()), rel=1e-3)


# --- options and training through the loop --------------------------------------------

def test_unknown_method_option_is_refused_by_name():
    with pytest.raises(ValueError, match="has no option.*top_kk"):
        WorldModel(DIMS, "hpm", {"top_kk": 2}, SMALL)


def test_the_workflows_entry_keys_are_no_model_options():
    with pytest.raises(ValueError, match="has no option.*seeds.*only the workflow reads"):
        WorldModel(DIMS, "cadm", {"seeds": [0]}, SMALL)


@pytest.mark.parametrize("kind, options, named", [
    ("hpm", {"similarity": "cosine"}, "option 'similarity'.*is not one of"),
    ("tmcl", {"heads": 1}, "option 'heads'.*less than the minimum"),
    ("cadm", {"encoder_hidden": []}, "option 'encoder_hidden'"),
])
def test_a_model_built_in_code_gets_the_config_schemas_option_checks(kind, options, named):
    with pytest.raises(ValueError, match=f"method kind '{kind}' {named}"):
        WorldModel(DIMS, kind, options, SMALL)


def test_hpm_prototypes_cover_every_trajectory_of_the_run(tmp_path):
    config = tiny_config(method="hpm", method_kind="hpm", method_options={"relation_samples": 8})
    data = [collect_random_episodes("pendulum", "train", s, 2, 25, 0) for s in config.train_settings]
    trained = loop.train(config, data, tmp_path)
    assert len(trained.method.trajectory_prototypes) == 4 + (config.iterations - 1) * config.episodes_per_iteration
    log = pd.read_csv(tmp_path / "log.csv")
    assert np.isfinite(log["loss_relation_environment"]).all()


@pytest.mark.parametrize("kind", ["hpm", "ria", "cadm", "tmcl"])
def test_each_method_learns_a_two_environment_system(kind):
    """s' = s + g * a with g = 0.5 or 2 per trajectory: every method's model fits it, and the z
    of the context-learning methods (from the history) separates the two environments. TMCL's
    heads can absorb the difference instead (its z clusters worst in the paper's Table 3), so
    there the head picked from the history must fit: its error is the lowest head's."""
    rng = np.random.default_rng(0)
    files = []
    for traj in range(8):
        gain = 0.5 if traj % 2 == 0 else 2.0
        s, obs, act, nxt = rng.normal(size=OBS), [], [], []
        for _ in range(40):
            a = rng.uniform(-1, 1, size=ACT)
            s_next = s + gain * a.repeat(OBS) * np.array([1.0, 0.5, -1.0])
            obs.append(s), act.append(a), nxt.append(s_next)
            s = s_next
        files.append(Episodes(env="pendulum", split="train", setting={"mass": gain, "length": 1.0}, seed=traj,
                              observations=np.array(obs), actions=np.array(act), rewards=np.zeros(40),
                              next_observations=np.array(nxt), episode=np.zeros(40, dtype=np.int64),
                              timestep=np.arange(40)))
    data = TransitionSet.from_episodes(files, K)
    config = training(method=kind, method_kind=kind, seed=0, base_seed=0, episode_length=40,
                              train_settings=[], dynamics=dynamics(hidden=32, layers=2, ensemble_size=2,
                                                                   probabilistic=False),
                              history_length=K, epochs=60, batch_size=64, segments_per_trajectory=2,
                              method_options={"context_dim": 4, "encoder_hidden": [32],
                                              **({"relation_samples": 24} if kind in ("hpm", "ria") else {}),
                                              **({"warmup_iterations": 0} if kind == "tmcl" else {})})
    w = loop.build_world(config, OBS, ACT, 8)
    optimizer = torch.optim.Adam(w.parameters(), lr=3e-3)
    first = loop.fit(w, optimizer, data, dataclasses.replace(config, epochs=1), np.random.default_rng(0))
    last = loop.fit(w, optimizer, data, config, np.random.default_rng(1))
    assert last["loss_prediction"] < 0.5 * first["loss_prediction"]
    late = data.timestep >= K
    z = w.embedding(data.observations[late], data.histories[late], data.log_factors[late]).numpy()
    labels = data.setting_index[late].numpy()
    if kind != "tmcl":
        assert cluster_scores(z, labels)["ari"] > 0.9
        return
    with torch.no_grad():
        obs, act, nxt = data.observations[late], data.actions[late], data.next_observations[late]
        context = w.online_context(obs, data.histories[late], data.log_factors[late])
        members = lambda x: x[None].expand(2, *x.shape)  # noqa: E731
        chosen = w.dynamics.loss(members(obs), members(act), members(context), members(nxt)).mean()
        heads = w.method.head_losses(w.dynamics, members(obs), members(act), members(nxt),
                                     members(context[:, :-3])).mean(dim=(0, 1))
    assert float(chosen) <= float(heads.min()) + 1e-6
