"""The interfaces of the sequence algorithms: policy names build what they say, REINFORCE's policy
has no critic, options are used or rejected, buffers keep time order, every constructor argument
is documented."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import CombinedExtractor
from stable_baselines3.common.utils import get_device
from test_algos import CueEnv, tiny
from torch import nn

from sb3_essgg.common.sequence import EpisodeBuffer, SequenceRolloutBuffer
from sb3_essgg.policies import (
    LSTMCore,
    SequenceActorCriticPolicy,
    SequenceActorPolicy,
    ThesisTrunk,
    TransformerCore,
)
from sb3_essgg.recurrent_a2c import RecurrentA2C
from sb3_essgg.reinforce import REINFORCE

pytestmark = pytest.mark.usefixtures("one_torch_thread")
BOX = spaces.Dict({"x": spaces.Box(-1, 1, (5,), np.float32)})
ACTIONS = spaces.MultiDiscrete([5, 3])
CORES = {"MultiInputLstmPolicy": "lstm", "MultiInputTransformerPolicy": "transformer",
         "MultiInputPolicy": "none"}


def cue_env(n_envs: int = 2):
    return make_vec_env(CueEnv, n_envs=n_envs, seed=0)


def policy(cls=SequenceActorCriticPolicy, **kwargs) -> SequenceActorCriticPolicy:
    torch.manual_seed(0)
    kwargs = dict(dict(hidden_dim=8, n_layers=1, n_heads=2, ff_dim=8, trunk_arch=[8],
                       net_arch=dict(pi=[8], vf=[8]),
                       features_extractor_class=CombinedExtractor,
                       features_extractor_kwargs={}), **kwargs)
    return cls(BOX, ACTIONS, lambda _: 1e-3, **kwargs)


@pytest.mark.parametrize("algo", [RecurrentA2C, REINFORCE])
def test_policy_names_build_what_they_say(algo) -> None:
    critic = algo is RecurrentA2C
    small = {k: v for k, v in tiny("lstm", essgg=False, width=8, critic=critic).items()
             if k != "sequence_model"}
    assert set(algo.policy_aliases) == {"SequencePolicy", *CORES}
    for name, core in CORES.items():
        model = algo(name, cue_env(), seed=0, policy_kwargs=small)
        assert model.policy.sequence_model == core and model.policy.has_critic is critic
        other = "lstm" if core != "lstm" else "transformer"
        with pytest.raises(ValueError, match="SequencePolicy"):
            algo(name, cue_env(), policy_kwargs=dict(small, sequence_model=other))
    for core in CORES.values():  # the generic name takes any core
        model = algo("SequencePolicy", cue_env(), policy_kwargs=dict(small, sequence_model=core))
        assert model.policy.sequence_model == core
    generic = algo("SequencePolicy", cue_env(), policy_kwargs=small)
    assert isinstance(generic.policy.sequence_core, type(
        algo("MultiInputLstmPolicy", cue_env(), policy_kwargs=small).policy.sequence_core))


def test_reinforce_policy_is_actor_only() -> None:
    model = REINFORCE("SequencePolicy", cue_env(),
                      policy_kwargs=tiny("lstm", essgg=False, width=8, critic=False))
    p = model.policy
    assert isinstance(p, SequenceActorPolicy) and p.value_net is None
    assert p.mlp_extractor.value_net is None and p.mlp_extractor.latent_dim_vf == 0
    assert not any("value" in name for name, _ in p.named_parameters())
    assert not any("value" in key for key in p.state_dict())
    obs = {"cue": torch.zeros(2, 3), "clock": torch.zeros(2, 1)}
    actions, values, log_prob, entropy, _ = p.act(obs, p.initial_state(2), torch.ones(2))
    assert values is None and log_prob.shape == entropy.shape == (2,)
    assert p.evaluate_actions(obs, actions, p.initial_state(2), torch.ones(1, 2))[0] is None
    with pytest.raises(RuntimeError, match="no value head"):
        p.predict_values(obs, p.initial_state(2), torch.ones(2))
    # Critic heads asked of an actor-only policy are dropped, not silently built or ignored.
    with pytest.warns(UserWarning, match="vf"):
        REINFORCE("SequencePolicy", cue_env(), policy_kwargs=tiny("lstm", False, 8))


def test_algorithms_reject_the_wrong_kind_of_policy() -> None:
    # REINFORCE checkpoints saved before the actor-only policy carry this class: they fail here.
    with pytest.raises(ValueError, match="actor-only"):
        REINFORCE(SequenceActorCriticPolicy, cue_env(), policy_kwargs=tiny("none", False, 8))
    with pytest.raises(ValueError, match="actor-critic"):
        RecurrentA2C(SequenceActorPolicy, cue_env(),
                     policy_kwargs=tiny("none", False, 8, critic=False))


def test_activation_fn_is_used_or_rejected() -> None:
    relu, tanh = policy(), policy(activation_fn=nn.Tanh)
    for p, act in ((relu, nn.ReLU), (tanh, nn.Tanh)):
        trunk = p.mlp_extractor
        kinds = {type(m) for net in (trunk.shared_net, trunk.policy_net, trunk.value_net)
                 for m in net}
        assert kinds == {nn.Linear, nn.LayerNorm, act}
    obs = {"x": torch.linspace(-1, 1, 10).view(2, 5)}
    with torch.no_grad():
        out = [p.act(obs, p.initial_state(2), torch.ones(2))[1] for p in (relu, tanh)]
    assert not torch.allclose(*out)  # same weights (seed), different activation
    with pytest.raises(TypeError, match="activation_fn"):
        policy(activation_fn=nn.Tanh())  # an instance, not the class
    with pytest.raises(TypeError, match="activation_fn"):
        ThesisTrunk(4, [4], [4], [4], activation_fn=torch.tanh)


def test_continuous_action_options_are_rejected() -> None:
    with pytest.raises(ValueError, match="use_sde"):
        policy(use_sde=True)
    with pytest.raises(ValueError, match="log_std_init"):
        policy(log_std_init=-1.0)
    with pytest.raises(ValueError, match="action_space"):
        SequenceActorCriticPolicy(BOX, spaces.Box(-1, 1, (2,)), lambda _: 1e-3,
                                  features_extractor_class=CombinedExtractor)
    with pytest.raises(ValueError, match="sequence_model"):
        policy(sequence_model="gru")
    with pytest.raises(ValueError, match="share_features_extractor"):
        policy(share_features_extractor=False)


def filled_rollout(n_envs: int = 4, n_steps: int = 3) -> RecurrentA2C:
    model = RecurrentA2C("SequencePolicy", cue_env(n_envs), n_steps=n_steps, seed=0,
                         policy_kwargs=tiny("lstm", False, 8))
    _, callback = model._setup_learn(n_steps * n_envs, None)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_steps)
    return model


def test_rollout_buffer_get_yields_time_ordered_sequences() -> None:
    buf = filled_rollout().rollout_buffer
    (whole,) = buf.get()
    ref = buf.sequences()
    for a, b in zip(whole, ref, strict=True):
        if isinstance(a, torch.Tensor):
            assert torch.equal(a, b)
    # Time-major: row t·B + b is step t of env b.
    assert torch.equal(whole.returns, torch.as_tensor(buf.returns).flatten())
    assert torch.equal(whole.observations["clock"].view(3, 4), torch.as_tensor(
        buf.observations["clock"][..., 0]))
    groups = list(buf.get(batch_size=2 * buf.buffer_size))  # 2 envs per batch
    assert len(groups) == 2
    for g, envs in zip(groups, (slice(0, 2), slice(2, 4)), strict=True):
        assert torch.equal(g.returns, torch.as_tensor(buf.returns[:, envs]).flatten())
        assert torch.equal(g.episode_starts, torch.as_tensor(buf.episode_starts[:, envs]))
        for s, full in zip(g.initial_state, whole.initial_state, strict=True):
            assert torch.equal(s, full[:, envs])
    for bad in (5, 0, 9):  # not whole sequences / not dividing the 4 envs
        with pytest.raises(ValueError, match="batch_size"):
            next(buf.get(batch_size=bad))
    with pytest.raises(NotImplementedError, match="time order"):
        buf.sample(4)


def test_rollout_buffer_initial_state_goes_in_through_a_method() -> None:
    buf = filled_rollout().rollout_buffer
    state = buf.initial_state
    assert len(state) == 2 and all(s.shape == (1, 4, 8) for s in state)
    with pytest.raises(AttributeError):
        buf.initial_state = state  # read-only: set_initial_state() is the way in
    with pytest.raises(ValueError, match="dim 1"):
        buf.set_initial_state(tuple(s[:, :3] for s in state))
    source = tuple(torch.ones_like(s) for s in state)
    buf.set_initial_state(source)
    source[0].zero_()  # the buffer keeps its own copy
    assert bool(buf.initial_state[0].eq(1).all())
    buf.reset()
    with pytest.raises(RuntimeError, match="set_initial_state"):
        _ = buf.initial_state
    with pytest.raises(RuntimeError, match="fill it"):
        buf.sequences()


def test_episode_buffer_is_an_sb3_buffer() -> None:
    assert issubclass(EpisodeBuffer, BaseBuffer)
    model = REINFORCE("SequencePolicy", cue_env(), n_episodes=3, seed=0,
                      policy_kwargs=tiny("none", False, 8, critic=False))
    _, callback = model._setup_learn(10_000, None)  # budget far away: a whole batch
    buf = model.rollout_buffer
    assert buf.size() == 0 and not buf.full and buf.device == get_device("auto")
    model.collect_rollouts(model.env, callback, buf, 0)
    assert buf.full and buf.size() == buf.pos == len(buf.complete) >= 3
    batch = buf.batch()
    assert len(batch.lengths) == buf.size() and batch.lengths.tolist() == [
        len(e["rewards"]) for e in buf.complete]
    np.random.seed(0)
    drawn = buf.sample(5)
    assert len(drawn.lengths) == 5 and int(drawn.mask.sum()) == int(drawn.lengths.sum())
    assert set(drawn.episode_returns.tolist()) <= set(batch.episode_returns.tolist())
    buf.reset()
    assert buf.size() == 0 and not buf.full
    with pytest.raises(RuntimeError, match="no complete episode"):
        buf.batch()
    with pytest.raises(ValueError, match="buffer_size"):
        EpisodeBuffer(0, CueEnv().observation_space, CueEnv().action_space)


def test_device_defaults_to_auto_like_sb3() -> None:
    for cls in (RecurrentA2C, REINFORCE, SequenceRolloutBuffer, EpisodeBuffer):
        assert inspect.signature(cls).parameters["device"].default == "auto", cls
    model = RecurrentA2C("SequencePolicy", cue_env(), policy_kwargs=tiny("none", False, 8))
    assert model.device == get_device("auto")
    assert next(model.policy.parameters()).device.type == model.device.type


@pytest.mark.parametrize("cls", [RecurrentA2C, REINFORCE, SequenceActorCriticPolicy,
                                 SequenceActorPolicy, SequenceRolloutBuffer, EpisodeBuffer,
                                 ThesisTrunk, LSTMCore, TransformerCore])
def test_every_constructor_argument_is_documented(cls) -> None:
    docs = cls.__doc__ or ""
    if cls is SequenceActorPolicy:  # "Arguments as SequenceActorCriticPolicy, except: …"
        docs += SequenceActorCriticPolicy.__doc__
    documented = set(re.findall(r":param (\w+):", docs))
    args = [n for n in inspect.signature(cls).parameters if n not in ("self", "kwargs")]
    assert not set(args) - documented, set(args) - documented
