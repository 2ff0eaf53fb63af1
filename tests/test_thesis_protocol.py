"""The thesis code's update rules as options: RecurrentA2C and REINFORCE on every complete
episode, per-episode return normalisation, one softmax over the (move, rotate) pairs, and a
training budget in episodes; each against a hand computation."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from stable_baselines3.common.env_util import make_vec_env
from test_algos import CueEnv, EndEnv, tiny

from sb3_essgg.callbacks import EpisodeBudget, with_episode_budget
from sb3_essgg.common.sequence import discounted_returns
from sb3_essgg.policies.joint_action import JointCategoricalDistribution
from sb3_essgg.recurrent_a2c import RecurrentA2C
from sb3_essgg.reinforce import REINFORCE
from sb3_essgg.reinforce.reinforce import normalise_per_episode

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def plain(sequence_model: str, critic: bool = True, **extra) -> dict:
    """A tiny policy over CueEnv's flat observations, no dropout, SGD (Δθ = the gradient)."""
    return dict(tiny(sequence_model, essgg=False, width=16, critic=critic), dropout=0.0,
                optimizer_class=torch.optim.SGD, optimizer_kwargs={}, **extra)


def one_episode(model) -> dict:
    """Collect one rollout (one complete episode) and return that episode's record."""
    _, callback = model._setup_learn(10_000, None, reset_num_timesteps=False)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    (episode,) = model.rollout_buffer.complete
    return episode


def hand_step(ref, loss: torch.Tensor) -> None:
    ref.optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(ref.parameters(), 0.5)
    ref.optimizer.step()


def assert_same_parameters(model, ref) -> None:
    for (name, a), b in zip(model.policy.named_parameters(), ref.parameters(), strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5, msg=name)


def replay(ref, episode: dict):
    """(values, log_prob, entropy) of one episode replayed from zero memory by ``ref``."""
    obs = {k: torch.as_tensor(v) for k, v in episode["obs"].items()}
    steps = len(episode["rewards"])
    starts = torch.zeros(steps, 1)
    starts[0] = 1.0
    return ref.evaluate_actions(obs, torch.as_tensor(episode["actions"]).long(),
                                ref.initial_state(1), starts)


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer"])
@pytest.mark.parametrize("joint_action", [False, True])
def test_a2c_episode_update_equals_a_hand_computation(sequence_model, joint_action):
    """One update per complete episode: G_t = Σ γ^i r_{t+i}, A = G − V, the loss of eq. 12."""
    gamma, vf_coef, ent_coef = 0.9, 1.0, 0.03
    model = RecurrentA2C("SequencePolicy", make_vec_env(CueEnv, n_envs=1, seed=0),
                         n_episodes=1, gamma=gamma, vf_coef=vf_coef, ent_coef=ent_coef,
                         learning_rate=0.05, seed=0, device="cpu",
                         policy_kwargs=plain(sequence_model, joint_action=joint_action))
    model.learn(12)  # a few updates, so that the weights are not the initial ones
    assert model._n_updates == 4  # CueEnv episodes are 3 steps: one update each
    episode = one_episode(model)
    ref = copy.deepcopy(model.policy)
    ref.set_training_mode(True)
    values, log_prob, entropy = replay(ref, episode)
    returns = torch.as_tensor(discounted_returns(episode["rewards"], gamma))
    advantage = returns - values.flatten().detach()
    loss = (-(advantage * log_prob).mean() + vf_coef * (returns - values.flatten()).square()
            .mean() - ent_coef * entropy.mean())
    hand_step(ref, loss)
    model.train()
    assert_same_parameters(model, ref)


def test_a2c_episode_update_treats_the_step_cap_as_the_end():
    """Truncated or terminated, the return of an all-zero-reward episode is 0: nothing is
    bootstrapped (the n-step update adds γ·V at truncation)."""
    model = RecurrentA2C("SequencePolicy", make_vec_env(EndEnv, n_envs=1, seed=0),
                         n_episodes=1, seed=0, policy_kwargs=plain("lstm"))
    for _ in range(4):  # EndEnv alternates terminate / truncate
        one_episode(model)
        batch = model.rollout_buffer.batch()
        assert torch.equal(batch.returns, torch.zeros_like(batch.returns))
    with pytest.raises(ValueError, match="n_episodes=0"):
        RecurrentA2C("SequencePolicy", make_vec_env(EndEnv, n_envs=1), n_episodes=0)


def test_per_episode_normalisation_by_hand():
    mask = torch.tensor([[True, True, True], [True, True, False], [True, False, False]])
    # episode 0: G = 1, 2, 3 (mean 2, sample std 1); episode 1: 5, 5 (std 0 → floor 0.01);
    # episode 2: one step (std 1 by definition; G − mean = 0)
    grid = torch.tensor([[1.0, 5.0, 7.0], [2.0, 5.0, 0.0], [3.0, 0.0, 0.0]])
    got = torch.zeros_like(grid)
    got[mask] = normalise_per_episode(grid[mask], mask)
    assert got[:, 0].tolist() == pytest.approx([-1.0, 0.0, 1.0])
    assert got[:2, 1].tolist() == [0.0, 0.0] and got[0, 2] == 0.0
    g = torch.tensor([0.0, 0.004])  # std 0.0028 < 0.01: divided by the floor
    assert normalise_per_episode(g, torch.ones(2, 1, dtype=torch.bool)).tolist() == \
        pytest.approx([-0.2, 0.2])
    with pytest.raises(ValueError, match="normalize_returns='per_step'"):
        REINFORCE("SequencePolicy", make_vec_env(CueEnv, n_envs=1), normalize_returns="per_step",
                  policy_kwargs=plain("none", critic=False))


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer"])
def test_reinforce_episode_update_equals_a_hand_computation(sequence_model):
    """The thesis code: one update after every episode, Ĝ = (G − mean) / max(std, 0.01)
    within the episode, loss −mean(Ĝ log π)."""
    gamma = 0.9
    model = REINFORCE("SequencePolicy", make_vec_env(CueEnv, n_envs=1, seed=0), n_episodes=1,
                      normalize_returns="episode", gamma=gamma, learning_rate=0.05, seed=0,
                      device="cpu", policy_kwargs=plain(sequence_model, critic=False,
                                                        joint_action=True))
    model.learn(12)
    assert model._n_updates == 4
    episode = one_episode(model)
    ref = copy.deepcopy(model.policy)
    ref.set_training_mode(True)
    _, log_prob, _ = replay(ref, episode)
    g = torch.as_tensor(discounted_returns(episode["rewards"], gamma)).double()
    weights = ((g - g.mean()) / max(float(g.std()), 0.01)).float()
    hand_step(ref, -(weights * log_prob).mean())
    model.train()
    assert_same_parameters(model, ref)


def test_joint_categorical_is_one_softmax_over_the_pairs():
    dist = JointCategoricalDistribution((5, 3))
    logits = torch.randn(4, 15, generator=torch.Generator().manual_seed(0))
    dist.proba_distribution(logits)
    pairs = torch.tensor([[0, 0], [1, 2], [4, 1], [3, 0]])
    index = pairs[:, 0] * 3 + pairs[:, 1]  # the env's last_action code
    assert torch.equal(dist.index_of(pairs), index)
    assert torch.allclose(dist.log_prob(pairs),
                          torch.log_softmax(logits, -1).gather(1, index[:, None])[:, 0])
    assert torch.equal(dist.unravel(index), pairs)
    mode = dist.mode()
    assert torch.equal(mode, dist.unravel(logits.argmax(-1))) and mode.shape == (4, 2)
    torch.manual_seed(0)
    draws = torch.cat([dist.sample() for _ in range(200)])
    assert draws.shape == (800, 2) and draws[:, 0].max() <= 4 and draws[:, 1].max() <= 2
    assert len({tuple(a) for a in draws.tolist()}) > 10  # every pair has its own probability


def test_joint_action_policy_saves_and_loads(tmp_path):
    model = RecurrentA2C("SequencePolicy", make_vec_env(CueEnv, n_envs=1, seed=0),
                         n_episodes=1, seed=0, policy_kwargs=plain("lstm", joint_action=True))
    assert isinstance(model.policy.action_dist, JointCategoricalDistribution)
    assert model.policy.action_net.out_features == 6  # MultiDiscrete([3, 2]): 6 pairs
    model.learn(6)
    model.save(tmp_path / "m.zip")
    loaded = RecurrentA2C.load(tmp_path / "m.zip", device="cpu")
    assert loaded.policy.joint_action and loaded.n_episodes == 1
    obs = make_vec_env(CueEnv, n_envs=1, seed=5).reset()
    a, _ = model.predict(obs, deterministic=True)
    b, _ = loaded.predict(obs, deterministic=True)
    assert a.shape == (1, 2) and np.array_equal(a, b)
    default = RecurrentA2C("SequencePolicy", make_vec_env(CueEnv, n_envs=1),
                           policy_kwargs=plain("lstm"))
    assert "joint_action" not in default.policy._get_constructor_parameters()


@pytest.mark.parametrize("algo", [REINFORCE, RecurrentA2C])
def test_episode_budget_trains_exactly_that_many_episodes(algo):
    critic = algo is RecurrentA2C
    model = algo("SequencePolicy", make_vec_env(CueEnv, n_envs=1, seed=0), n_episodes=1,
                 seed=0, policy_kwargs=plain("none", critic=critic))
    budget = EpisodeBudget(5)
    model.learn(10_000, callback=budget)
    assert model._n_updates == 5 and budget.n_episodes == 5
    assert model.num_timesteps == 5 * 3 + 1  # the step that found the budget spent
    with pytest.raises(ValueError, match="max_episodes=0"):
        EpisodeBudget(0)


def test_with_episode_budget_keeps_the_blocks_callbacks():
    block = {"callback": "sb3_essgg.callbacks.EpisodeMetricsCallback", "n_envs": 1}
    out = with_episode_budget(block, 10_000)
    assert out["callback"] == ["sb3_essgg.callbacks.EpisodeMetricsCallback",
                               {"sb3_essgg.callbacks.EpisodeBudget": {"max_episodes": 10_000}}]
    assert block["callback"] == "sb3_essgg.callbacks.EpisodeMetricsCallback"  # not modified
    assert with_episode_budget({}, 3)["callback"] == [
        {"sb3_essgg.callbacks.EpisodeBudget": {"max_episodes": 3}}]


def test_thesis_blocks_run_the_thesis_code_protocol_and_keep_the_sb3_one():
    from sb3_essgg.zoo.blocks import METRICS_CALLBACK
    from sb3_essgg.zoo.thesis import thesis_hyperparams

    a2c, reinforce = (thesis_hyperparams(algo, "lstm", "none")
                      for algo in ("recurrent_a2c", "reinforce"))
    for block in (a2c, reinforce):
        assert block["n_episodes"] == 1 and block["n_envs"] == 1
        assert block["policy_kwargs"]["joint_action"] is True
        env = block["env_kwargs"]
        assert (env["scene_sampling"], env["credit_start_view"], env["visibility"]) == (
            "fixed", True, "thesis")
        assert block["callback"] == [METRICS_CALLBACK, {
            "sb3_essgg.callbacks.EpisodeBudget": {"max_episodes": 10_000}}]
        assert block["n_timesteps"] == 400_000
    assert reinforce["normalize_returns"] == "episode" and "normalize_returns" not in a2c
    old_a2c, old_reinforce = (thesis_hyperparams(algo, "lstm", "none", protocol="sb3")
                              for algo in ("recurrent_a2c", "reinforce"))
    assert "n_episodes" not in old_a2c and old_a2c["n_steps"] == 40
    assert old_reinforce["n_episodes"] == 10 and "normalize_returns" not in old_reinforce
    for block in (old_a2c, old_reinforce):
        assert "joint_action" not in block["policy_kwargs"]
        assert block["env_kwargs"]["scene_sampling"] == "cycle"
        assert "credit_start_view" not in block["env_kwargs"]
        assert block["callback"] == METRICS_CALLBACK and block["n_timesteps"] == 266_000
    with pytest.raises(ValueError, match="protocol='thesis_code'"):
        thesis_hyperparams("recurrent_a2c", "lstm", protocol="thesis_code")
