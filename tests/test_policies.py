"""SequenceActorCriticPolicy and its cores: causality, resets, incremental = replay, predict."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import CombinedExtractor
from torch import nn

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.experiments.episodes import run_episodes
from sb3_essgg.policies import (
    CachedEncoderLayer,
    LSTMCore,
    SequenceActorCriticPolicy,
    TransformerCore,
)

TOL = 1e-5


pytestmark = pytest.mark.usefixtures("one_torch_thread")
BOX = spaces.Dict({"x": spaces.Box(-1, 1, (5,), np.float32)})
ACTIONS = spaces.MultiDiscrete([5, 3])


def tiny_policy(sequence_model: str, window: int = 40, space: spaces.Dict = BOX,
                **extractor: object) -> SequenceActorCriticPolicy:
    torch.manual_seed(0)
    kwargs: dict = dict(features_extractor_class=CombinedExtractor, features_extractor_kwargs={})
    if extractor:
        kwargs = dict(features_extractor_kwargs=extractor)
    return SequenceActorCriticPolicy(
        space, ACTIONS, lambda _: 1e-3, sequence_model=sequence_model, hidden_dim=16,
        n_layers=2, n_heads=2, ff_dim=16, context_window=window, trunk_arch=[16, 16],
        net_arch=dict(pi=[16], vf=[16]), **kwargs).eval()


def starts_with(t: int, b: int, boundaries: dict[int, list[int]]) -> torch.Tensor:
    """(T, B) episode starts: 1 at step 0 and at the given steps of the given envs."""
    s = torch.zeros(t, b)
    s[0] = 1
    for env, steps in boundaries.items():
        s[steps, env] = 1
    return s


def test_cached_layer_equals_torch_layer_with_causal_mask() -> None:
    torch.manual_seed(0)
    layer = CachedEncoderLayer(16, 4, 24, 0.1).eval()
    x = torch.randn(3, 7, 16)
    ref = nn.TransformerEncoderLayer.forward(
        layer, x, src_mask=nn.Transformer.generate_square_subsequent_mask(7), is_causal=True)
    pos = torch.arange(7).expand(3, 7)
    empty, none = torch.zeros(3, 0, 16), torch.zeros(3, 0, dtype=torch.long)
    out, _, _ = layer.attend(x, pos, torch.zeros_like(pos), empty, empty, none, none, 100)
    assert torch.allclose(out, ref, atol=TOL)


@pytest.mark.parametrize("window", [40, 3])
def test_transformer_incremental_equals_replay(window: int) -> None:
    torch.manual_seed(1)
    core = TransformerCore(6, 16, 2, 2, 24, 0.1, window=window).eval()
    x = torch.randn(11, 3, 6)
    starts = starts_with(11, 3, {0: [4], 1: [9]})
    with torch.no_grad():
        replay, _ = core(x, starts, core.initial_state(3))
        state, steps = core.initial_state(3), []
        for t in range(11):  # acting: one step at a time over the key/value cache
            out, state = core(x[t:t + 1], starts[t:t + 1], state)
            steps.append(out)
        # A replay that continues from a stored mid-episode state (a rollout boundary).
        first, mid = core(x[:6], starts[:6], core.initial_state(3))
        rest, _ = core(x[6:], starts[6:], mid)
    assert torch.allclose(torch.cat(steps), replay, atol=TOL)
    assert torch.allclose(torch.cat([first, rest]), replay, atol=TOL)


def test_transformer_window_limits_context() -> None:
    torch.manual_seed(2)
    core = TransformerCore(6, 16, 2, 2, 24, 0.0, window=3).eval()
    x = torch.randn(8, 1, 6)
    starts = starts_with(8, 1, {})
    y = x.clone()
    y[0] += 5.0
    with torch.no_grad():
        a, _ = core(x, starts, core.initial_state(1))
        b, _ = core(y, starts, core.initial_state(1))
    # Step 0 is in the context of steps 0–2 only (the second layer sees 2 + 2 back at most).
    assert not torch.allclose(a[2], b[2], atol=1e-3)
    assert torch.allclose(a[5:], b[5:], atol=TOL)


@pytest.mark.parametrize("sequence_model", ["transformer", "lstm"])
def test_outputs_are_causal(sequence_model: str) -> None:
    policy = tiny_policy(sequence_model)
    torch.manual_seed(3)
    obs = torch.rand(10, 2, 5) * 2 - 1
    actions = torch.randint(0, 3, (20, 2))
    starts = starts_with(10, 2, {})
    changed = obs.clone()
    changed[6:] = -changed[6:]  # change steps 6–9 of both episodes
    state = policy.initial_state(2)
    with torch.no_grad():
        v1, lp1, h1 = policy.evaluate_actions({"x": obs.reshape(20, 5)}, actions, state, starts)
        v2, lp2, h2 = policy.evaluate_actions({"x": changed.reshape(20, 5)}, actions, state,
                                              starts)
    early = slice(0, 12)  # steps 0–5, time-major
    assert torch.allclose(lp1[early], lp2[early], atol=TOL)
    assert torch.allclose(v1[early], v2[early], atol=TOL)
    assert torch.allclose(h1[early], h2[early], atol=TOL)
    assert not torch.allclose(lp1[12:], lp2[12:], atol=1e-4)


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer"])
def test_memory_resets_at_episode_boundaries_inside_a_batch(sequence_model: str) -> None:
    torch.manual_seed(4)
    core = (LSTMCore(6, 16, 2) if sequence_model == "lstm"
            else TransformerCore(6, 16, 2, 2, 24, 0.0)).eval()
    x = torch.randn(9, 2, 6)
    starts = starts_with(9, 2, {0: [5]})
    with torch.no_grad():
        out, _ = core(x, starts, core.initial_state(2))
        fresh, _ = core(x[5:, :1], starts_with(4, 1, {}), core.initial_state(1))
        # A non-zero memory before step 0 changes the first episode only where it continues.
        warm = core(torch.randn(3, 2, 6), torch.zeros(3, 2), core.initial_state(2))[1]
        continuing = starts.clone()
        continuing[0] = 0  # both episodes began before this batch
        cont, _ = core(x, continuing, warm)
    assert torch.allclose(out[5:, 0], fresh[:, 0], atol=TOL)  # reset inside the batch
    assert not torch.allclose(cont[:5, 0], out[:5, 0], atol=1e-4)  # memory was used …
    assert torch.allclose(cont[5:, 0], out[5:, 0], atol=TOL)  # … and dropped at the boundary
    assert not torch.allclose(cont[:, 1], out[:, 1], atol=1e-4)  # env 1 never restarts


def test_lstm_single_step_equals_the_sequence_kernel() -> None:
    """One step (acting) runs the cell layer by layer; it must equal ``nn.LSTM`` on the same
    step, with the memory zeroed where an episode starts, with and without gradients."""
    torch.manual_seed(5)
    core = LSTMCore(6, 16, 2)
    x, starts = torch.randn(1, 3, 6), torch.tensor([[0.0, 1.0, 0.0]])
    h, c = torch.randn(2, 3, 16), torch.randn(2, 3, 16)
    keep = (1 - starts).view(1, 3, 1)
    want, (want_h, want_c) = core.lstm(x, (h * keep, c * keep))
    out, (got_h, got_c) = core(x, starts, (h, c))
    for got, ref in ((out, want), (got_h, want_h), (got_c, want_c)):
        torch.testing.assert_close(got, ref, atol=TOL, rtol=TOL)
    out.sum().backward()
    grads = [p.grad.clone() for p in core.parameters()]
    core.zero_grad()
    want.sum().backward()
    for got, ref in zip(grads, (p.grad for p in core.parameters()), strict=True):
        torch.testing.assert_close(got, ref, atol=TOL, rtol=TOL)
    with torch.no_grad():
        torch.testing.assert_close(core(x, starts, (h, c))[0], want.detach(), atol=TOL, rtol=TOL)
    assert not torch.allclose(out[0, 1], core(x, torch.zeros(1, 3), (h, c))[0][0, 1], atol=1e-4)


def test_lstm_replay_equals_step_by_step_with_resets() -> None:
    """A replay runs each episode segment as a packed sequence: outputs, final memory and
    every gradient equal nn.LSTM stepped one step at a time per env, its memory zeroed at
    each episode start (starts at step 0 and inside the batch, an env without any)."""
    torch.manual_seed(6)
    core = LSTMCore(6, 16, 2)
    steps, envs = 9, 3
    x = torch.randn(steps, envs, 6, requires_grad=True)
    h = torch.randn(2, envs, 16, requires_grad=True)
    c = torch.randn(2, envs, 16)
    starts = starts_with(steps, envs, {0: [4, 5], 1: [8]})
    starts[0, 2] = 0  # env 2 continues its episode through the whole batch
    weights = torch.linspace(-1, 1, steps * envs * 16).view(steps, envs, 16)

    def grads(loss: torch.Tensor) -> list[torch.Tensor]:
        core.zero_grad()
        x.grad = h.grad = None
        loss.backward()
        return [x.grad.clone(), h.grad.clone()] + [p.grad.clone() for p in core.parameters()]

    out, (got_h, got_c) = core(x, starts, (h, c))
    got = grads((out * weights).sum() + got_h.sum())
    want_out, want_h, want_c = [], [], []
    for env in range(envs):
        state = (h[:, env:env + 1], c[:, env:env + 1])
        rows = []
        for t in range(steps):
            if starts[t, env]:
                state = tuple(torch.zeros_like(s) for s in state)
            row, state = core.lstm(x[t:t + 1, env:env + 1], state)
            rows.append(row)
        want_out.append(torch.cat(rows))
        want_h.append(state[0])
        want_c.append(state[1])
    want_out, want_h = torch.cat(want_out, 1), torch.cat(want_h, 1)
    torch.testing.assert_close(out, want_out, atol=TOL, rtol=TOL)
    torch.testing.assert_close(got_h, want_h, atol=TOL, rtol=TOL)
    torch.testing.assert_close(got_c, torch.cat(want_c, 1), atol=TOL, rtol=TOL)
    for a, b in zip(got, grads((want_out * weights).sum() + want_h.sum()), strict=True):
        torch.testing.assert_close(a, b, atol=TOL, rtol=TOL)
    assert got[1][:, 0].abs().max() == 0 and got[1][:, 2].abs().max() > 1e-3  # reset vs carried


def test_thesis_architecture() -> None:
    for model in ("lstm", "transformer"):
        p = SequenceActorCriticPolicy(BOX, ACTIONS, lambda _: 1e-4, sequence_model=model,
                                      features_extractor_class=CombinedExtractor,
                                      features_extractor_kwargs={})
        assert isinstance(p.optimizer, torch.optim.Adam)
        group = p.optimizer.param_groups[0]
        assert group["eps"] == 1e-5 and group["fused"] is True and group["lr"] == 1e-4
        if model == "lstm":
            lstm = p.sequence_core.lstm
            assert (lstm.hidden_size, lstm.num_layers) == (512, 2)
        else:
            layers = p.sequence_core.layers
            assert len(layers) == 2 and p.sequence_core.window == 40
            assert layers[0].self_attn.num_heads == 4 and layers[0].linear1.out_features == 512
            assert layers[0].self_attn.embed_dim == 512 and layers[0].dropout.p == 0.1
    kinds = [type(m).__name__ for m in p.mlp_extractor.shared_net]
    assert kinds == ["Linear", "LayerNorm", "ReLU"] * 2
    for head in (p.mlp_extractor.policy_net, p.mlp_extractor.value_net):
        assert [type(m).__name__ for m in head] == ["Linear", "LayerNorm", "ReLU"]
        assert head[0].out_features == 512
    assert p.action_net.out_features == 5 + 3 and p.value_net.out_features == 1


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer", "none"])
def test_predict_like_recurrent_ppo_on_essgg(sequence_model: str) -> None:
    env = gym.make("ESSGG-v0", scenes=["FloorPlan4"], observe_rgb=False, max_steps=4)
    policy = tiny_policy(sequence_model, space=env.observation_space, vision="none",
                         graph_hidden=8, graph_heads=2)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, deterministic=True)
    assert action.shape == (2,) and env.action_space.contains(action)
    if sequence_model == "none":
        assert state is None
        return
    assert all(s.shape[1] == 1 for s in state)
    batch = {k: np.stack([v, v]) for k, v in obs.items()}
    actions, state2 = policy.predict(batch, state=tuple(np.concatenate([s, s], 1)
                                                        for s in state),
                                     episode_start=np.array([True, False]), deterministic=True)
    assert actions.shape == (2, 2)
    # episode_start=True is a fresh episode: same as state=None for env 0.
    assert all(np.allclose(s2[:, 0], s[:, 0], atol=TOL) for s2, s in zip(state2, state,
                                                                         strict=True))
    assert not all(np.allclose(s2[:, 1], s[:, 0], atol=TOL) for s2, s in zip(state2, state,
                                                                             strict=True))
    records = run_episodes(env, policy, 2, seed=0, deterministic=True)  # evaluation loop
    assert len(records) == 2 and all(1 <= r["steps"] <= 4 for r in records)


def test_fused_adam_default_matches_the_plain_adam_update() -> None:
    fused = tiny_policy("lstm")
    plain = SequenceActorCriticPolicy(
        BOX, ACTIONS, lambda _: 1e-3, sequence_model="lstm", hidden_dim=16, n_layers=2,
        trunk_arch=[16, 16], net_arch=dict(pi=[16], vf=[16]),
        features_extractor_class=CombinedExtractor, features_extractor_kwargs={},
        optimizer_kwargs={"eps": 1e-5})
    plain.load_state_dict(fused.state_dict())
    assert plain.optimizer.param_groups[0]["fused"] is not True
    obs = {"x": torch.linspace(-1, 1, 15).view(3, 5)}
    for policy in (fused, plain):
        for _ in range(3):
            values, log_prob, _ = policy.evaluate_actions(
                obs, torch.tensor([[1, 2], [0, 0], [4, 1]]), policy.initial_state(3),
                torch.ones(1, 3))
            policy.optimizer.zero_grad()
            (values.square().mean() - log_prob.mean()).backward()
            policy.optimizer.step()
    for (name, a), b in zip(fused.state_dict().items(), plain.state_dict().values(),
                            strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5, msg=name)
    assert not torch.equal(fused.action_net.weight, tiny_policy("lstm").action_net.weight)
