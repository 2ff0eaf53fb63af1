"""The acting memo's scope in training (sb3_essgg/features/state_memo.py): the rollout
collection of RecurrentA2C and REINFORCE enters it, SB3's A2C and sb3-contrib's RecurrentPPO
enter it through ActingMemoCallback (the memo serves there: hits are counted, and the rollout
equals one computed without the memo); it is empty and off after each collection, also when
the collection raises or an exception escapes ``learn`` mid-rollout (then a weight edit is
not served stale values); outside it (``predict`` after a ``param.data`` write) the memo never
serves; the zoo's SB3 configs list the callback first."""

from __future__ import annotations

import copy

import pytest
import torch
from rl_zoo3.utils import get_callback_list
from sb3_contrib import RecurrentPPO
from stable_baselines3 import A2C
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import obs_as_tensor
from test_state_memo import is_empty

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.callbacks import ActingMemoCallback
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.features.state_memo import memos_of
from sb3_essgg.recurrent_a2c import RecurrentA2C
from sb3_essgg.reinforce import REINFORCE
from sb3_essgg.zoo.registry import AGENTS, registry_hyperparams

TOL = dict(atol=1e-5, rtol=1e-5)
ENV_KWARGS = dict(scenes=["FloorPlan4"], observe_rgb=False, max_steps=6)
EXTRACTOR = dict(vision="none", graph_hidden=8, graph_heads=2)

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _env():
    return make_vec_env("ESSGG-v0", n_envs=2, seed=0, env_kwargs=ENV_KWARGS)


def _model(algo: str, memo: bool = True):
    """A tiny model of ``algo`` (its extractor's ``acting_memo=memo``) on two FloorPlan4 envs."""
    extractor = dict(EXTRACTOR, acting_memo=memo)
    sb3 = dict(features_extractor_class=ESSGGExtractor, features_extractor_kwargs=extractor,
               net_arch=[16])
    if algo == "a2c":
        return A2C("MultiInputPolicy", _env(), n_steps=8, seed=0, device="cpu",
                   policy_kwargs=sb3)
    if algo == "recurrent_ppo":
        return RecurrentPPO("MultiInputLstmPolicy", _env(), n_steps=8, batch_size=16, seed=0,
                            device="cpu", policy_kwargs=dict(sb3, lstm_hidden_size=16))
    sequence = dict(sequence_model="lstm", hidden_dim=16, n_layers=1, trunk_arch=[16],
                    features_extractor_kwargs=extractor)
    if algo == "recurrent_a2c":
        return RecurrentA2C("SequencePolicy", _env(), n_steps=8, seed=0, device="cpu",
                            policy_kwargs=dict(sequence, net_arch=dict(pi=[16], vf=[16])))
    return REINFORCE("SequencePolicy", _env(), n_episodes=2, seed=0, device="cpu",
                     policy_kwargs=dict(sequence, net_arch=dict(pi=[16])))


def _hits(model) -> int:
    return sum(m.hits for m in memos_of(model.policy))


def _all_closed(model) -> bool:
    memos = memos_of(model.policy)
    return len(memos) == 2 and all(not m.active and is_empty(m) for m in memos)


def _collect(model, callback: BaseCallback | None = None):
    """One rollout collection of ``model`` (``callback``: given to it); returns the buffer."""
    _, callback = model._setup_learn(10_000, callback, reset_num_timesteps=True)
    callback.on_training_start(locals(), globals())
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    return model.rollout_buffer


def _acted(algo: str, buffer) -> dict[str, torch.Tensor]:
    """What acting computed in a rollout: log-probs and values (REINFORCE: log-probs)."""
    if algo == "reinforce":
        batch = buffer.batch()
        return {"log_prob": batch.old_log_prob, "actions": torch.as_tensor(batch.actions)}
    return {"log_prob": torch.as_tensor(buffer.log_probs), "values": torch.as_tensor(buffer.values),
            "actions": torch.as_tensor(buffer.actions)}


@pytest.mark.parametrize("algo", ["recurrent_a2c", "reinforce", "a2c", "recurrent_ppo"])
def test_a_rollout_collection_serves_from_the_memo_and_equals_a_fresh_one(algo):
    sb3 = algo in ("a2c", "recurrent_ppo")  # SB3's algorithms: through the callback
    model = _model(algo)
    acted = _acted(algo, copy.deepcopy(_collect(model, ActingMemoCallback() if sb3 else None)))
    assert _hits(model) > 0 and _all_closed(model)
    fresh = _model(algo, memo=False)
    want = _acted(algo, _collect(fresh, ActingMemoCallback() if sb3 else None))
    assert _hits(fresh) == 0
    for key, value in want.items():
        torch.testing.assert_close(acted[key], value, **TOL)


def test_sb3_a2c_without_the_callback_never_serves():
    model = _model("a2c")
    _collect(model)
    assert _hits(model) == 0 and _all_closed(model)


class _FailAt(BaseCallback):
    """Raises at the ``at``-th env step (an env or a callback failing mid-rollout)."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.n_calls == self.at:
            raise RuntimeError("env failed")
        return True


@pytest.mark.parametrize("algo", ["recurrent_a2c", "reinforce"])
def test_a_failing_rollout_leaves_the_memo_off_and_empty(algo):
    model = _model(algo)
    with pytest.raises(RuntimeError, match="env failed"):
        _collect(model, _FailAt(4))
    assert _hits(model) > 0 and _all_closed(model)


@pytest.mark.parametrize("algo", ["a2c", "recurrent_ppo", "recurrent_a2c", "reinforce"])
def test_an_exception_escaping_learn_mid_rollout_leaves_the_memo_closed(algo):
    model = _model(algo)
    callbacks = [ActingMemoCallback(), _FailAt(4)] if algo in ("a2c", "recurrent_ppo") else [
        _FailAt(4)]
    with pytest.raises(RuntimeError, match="env failed"):
        model.learn(64, callback=callbacks)  # SB3 calls no callback when learn raises
    assert _hits(model) > 0 and _all_closed(model)
    model.learn(8, callback=ActingMemoCallback())
    assert _all_closed(model)


def test_an_edit_after_an_interrupted_learn_is_not_served_stale_values():
    model = _model("a2c")
    with pytest.raises(RuntimeError, match="env failed"):
        model.learn(64, callback=[ActingMemoCallback(), _FailAt(4)])
    obs = obs_as_tensor(model._last_obs, "cpu")  # acted on in the rollout: in the memo
    hits = _hits(model)
    with torch.no_grad():
        for p in model.policy.features_extractor.parameters():
            p.add_(0.5)
        got = model.policy.predict_values(obs)
    fresh = _model("a2c", memo=False)
    fresh.policy.load_state_dict(model.policy.state_dict())
    with torch.no_grad():
        torch.testing.assert_close(got, fresh.policy.predict_values(obs), **TOL)
    assert _hits(model) == hits


def test_predict_after_a_param_data_write_uses_the_new_weights():
    model, other = _model("a2c"), _model("a2c", memo=False)
    model.learn(16, callback=ActingMemoCallback())  # memo filled in the rollouts
    obs = model.env.reset()
    hits = _hits(model)
    with torch.no_grad():  # other's weights written the way SB3's polyak_update writes them
        for p, q in zip(model.policy.parameters(), other.policy.parameters(), strict=True):
            p.data.copy_(q.data)
    for deterministic in (True, False):
        torch.manual_seed(0)
        got = model.predict(obs, deterministic=deterministic)[0]
        torch.manual_seed(0)
        assert (got == other.predict(obs, deterministic=deterministic)[0]).all()
    obs_tensor = obs_as_tensor(obs, "cpu")
    with torch.no_grad():
        torch.testing.assert_close(model.policy.predict_values(obs_tensor),
                                   other.policy.predict_values(obs_tensor), **TOL)
    assert _hits(model) == hits and _all_closed(model)


@pytest.mark.parametrize("config", [n for n, s in AGENTS.items()
                                    if s.algo in ("a2c", "ppo", "ppo_lstm")
                                    and not n.startswith("explorer")])
def test_zoo_sb3_configs_list_the_memo_callback_first(config):
    block = registry_hyperparams(config)["ESSGG-v0"]
    callbacks = get_callback_list(block)
    assert isinstance(callbacks[0], ActingMemoCallback) and len(callbacks) == 2
