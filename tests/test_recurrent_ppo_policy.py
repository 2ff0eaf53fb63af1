"""SegmentedLstmPolicy: sb3-contrib's MultiInputLstmPolicy with a one-call training replay."""

from __future__ import annotations

import pytest
import torch
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentMultiInputActorCriticPolicy
from stable_baselines3.common.env_util import make_vec_env

from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.policies.recurrent_ppo import SegmentedLstmPolicy

N_ENVS, N_STEPS = 2, 48  # 48 > the 40-step cap: every env's rollout holds an episode start


@pytest.fixture(scope="module")
def filled():
    """A RecurrentPPO with SegmentedLstmPolicy after one rollout, and sb3-contrib's policy with
    the same weights."""
    env = make_vec_env("ESSGG-v0", n_envs=N_ENVS, seed=0,
                       env_kwargs={"observe_rgb": False, "max_steps": 40})
    policy_kwargs = {"features_extractor_class": ESSGGExtractor,
                     "features_extractor_kwargs": {"vision": "none", "graph_hidden": 16,
                                                   "graph_layers": 1,
                                                   "node_frame": "egocentric"},
                     "lstm_hidden_size": 16, "n_lstm_layers": 2,
                     "net_arch": {"pi": [16], "vf": [16]}}
    model = RecurrentPPO(SegmentedLstmPolicy, env, n_steps=N_STEPS, batch_size=N_STEPS,
                         seed=0, device="cpu", policy_kwargs=policy_kwargs)
    model._setup_learn(N_ENVS * N_STEPS)
    model.collect_rollouts(model.env, model._init_callback(None), model.rollout_buffer,
                           n_rollout_steps=N_STEPS)
    reference = RecurrentMultiInputActorCriticPolicy(
        model.observation_space, model.action_space, lambda _: 3e-4, **policy_kwargs)
    reference.load_state_dict(model.policy.state_dict())
    return model, reference


def _evaluate(policy, data):
    policy.zero_grad()
    values, log_prob, entropy = policy.evaluate_actions(
        data.observations, data.actions, data.lstm_states, data.episode_starts)
    (values.sum() + log_prob.sum() + entropy.sum()).backward()
    grads = {n: p.grad.clone() for n, p in policy.named_parameters() if p.grad is not None}
    return torch.cat([values.flatten(), log_prob, entropy]).detach(), grads


def _count_lstm_calls(policy):
    calls = []
    hooks = [m.register_forward_hook(lambda *_: calls.append(1))
             for m in (policy.lstm_actor, policy.lstm_critic)]
    return calls, hooks


def test_replay_equals_sb3_contrib_in_one_call_per_lstm(filled):
    model, reference = filled
    for data in model.rollout_buffer.get(N_STEPS):
        assert bool(data.episode_starts.any())  # sb3-contrib steps this minibatch one by one
        calls, hooks = _count_lstm_calls(model.policy)
        ours, our_grads = _evaluate(model.policy, data)
        for h in hooks:
            h.remove()
        assert len(calls) == 2  # actor and critic LSTM, one call each
        theirs, their_grads = _evaluate(reference, data)
        torch.testing.assert_close(ours, theirs, rtol=0, atol=1e-6)
        assert our_grads.keys() == their_grads.keys()
        for name, grad in our_grads.items():
            torch.testing.assert_close(grad, their_grads[name], rtol=1e-4, atol=1e-6,
                                       msg=name)


def test_an_episode_start_inside_a_sequence_is_stepped(filled):
    model, _ = filled
    lstm = model.policy.lstm_actor
    n_seq, steps = 3, 5
    features = torch.randn(n_seq * steps, lstm.input_size)
    states = tuple(torch.randn(2, n_seq, lstm.hidden_size) for _ in range(2))
    starts = torch.zeros(n_seq, steps)
    starts[:, 0] = torch.tensor([1.0, 0.0, 1.0])
    starts[1, 3] = 1.0  # mid-sequence: the one-call replay would be wrong here
    args = (features, states, starts.reshape(-1), lstm)
    with torch.no_grad():
        ours, (h, c) = SegmentedLstmPolicy._process_sequence(*args)
        theirs, (h_ref, c_ref) = RecurrentMultiInputActorCriticPolicy._process_sequence(*args)
    torch.testing.assert_close(ours, theirs)
    torch.testing.assert_close(h, h_ref)
    # and without it, the one call resets exactly the sequences that start an episode
    starts[1, 3] = 0.0
    with torch.no_grad():
        ours, _ = SegmentedLstmPolicy._process_sequence(features, states, starts.reshape(-1),
                                                        lstm)
        theirs, _ = RecurrentMultiInputActorCriticPolicy._process_sequence(
            features, states, starts.reshape(-1), lstm)
    torch.testing.assert_close(ours, theirs, rtol=0, atol=1e-6)
