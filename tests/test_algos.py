"""RecurrentA2C and REINFORCE: training replays equal acting, bootstrapping, episode batches,
learning a memory task, save/load, and rl-zoo training + evaluation end to end."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import CombinedExtractor
from stable_baselines3.common.utils import obs_as_tensor

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.checkpoints import experiment_dir
from sb3_essgg.common.sequence import discounted_returns
from sb3_essgg.recurrent_a2c import RecurrentA2C
from sb3_essgg.reinforce import REINFORCE, normalise_returns
from sb3_essgg.zoo import register_zoo

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-5
ESSGG_KWARGS = dict(scenes=["FloorPlan4"], observe_rgb=False, max_steps=6)


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def tiny(sequence_model: str, essgg: bool = True, width: int = 16, critic: bool = True) -> dict:
    """policy_kwargs of a tiny policy (ESSGG extractor with 8-wide graphs, or flat Box obs);
    ``critic=False``: the heads of an actor-only policy (REINFORCE)."""
    extractor = (dict(features_extractor_kwargs=dict(vision="none", graph_hidden=8,
                                                     graph_heads=2)) if essgg else
                 dict(features_extractor_class=CombinedExtractor, features_extractor_kwargs={}))
    return dict(sequence_model=sequence_model, hidden_dim=width, n_layers=1, n_heads=2,
                ff_dim=width, dropout=0.1, context_window=40, trunk_arch=[width],
                net_arch=dict(pi=[width], vf=[width]) if critic else dict(pi=[width]),
                **extractor)


def essgg_env(n_envs: int = 2):
    return make_vec_env("ESSGG-v0", n_envs=n_envs, seed=0, env_kwargs=ESSGG_KWARGS)


class CueEnv(gym.Env):
    """Memory task: a cue c ∈ {0, 1, 2} is visible at step 0 only; at step 2 (the last) the
    reward is 1 iff move == c. A clock is observed, so only the cue needs memory: without
    memory the best return is 1/3."""

    def __init__(self) -> None:
        self.observation_space = spaces.Dict({"cue": spaces.Box(0, 1, (3,), np.float32),
                                              "clock": spaces.Box(0, 1, (1,), np.float32)})
        self.action_space = spaces.MultiDiscrete([3, 2])

    def _obs(self) -> dict[str, np.ndarray]:
        cue = np.zeros(3, np.float32)
        if self.t == 0:
            cue[self.cue] = 1.0
        return {"cue": cue, "clock": np.array([self.t / 2], np.float32)}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.cue = 0, int(self.np_random.integers(3))
        return self._obs(), {}

    def step(self, action):
        last = self.t == 2
        reward = float(last and int(action[0]) == self.cue)
        self.t += 1
        return self._obs(), reward, last, False, {}


class EndEnv(CueEnv):
    """Two-step episodes with zero reward that alternately terminate and truncate."""

    episodes = 0

    def step(self, action):
        self.t += 1
        if self.t < 2:
            return self._obs(), 0.0, False, False, {}
        self.episodes += 1
        odd = self.episodes % 2 == 1
        return self._obs(), 0.0, odd, not odd, {}


def mean_return(model, n_envs: int = 8, episodes: int = 96) -> float:
    env = make_vec_env(CueEnv, n_envs=n_envs, seed=123)
    obs, state, starts = env.reset(), None, np.ones(n_envs, bool)
    total = done = 0.0
    while done < episodes:
        action, state = model.predict(obs, state=state, episode_start=starts,
                                      deterministic=True)
        obs, reward, starts, _ = env.step(action)
        total, done = total + reward.sum(), done + starts.sum()
    return total / done


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer", "none"])
def test_a2c_training_replay_equals_rollout(sequence_model: str) -> None:
    model = RecurrentA2C("SequencePolicy", essgg_env(), n_steps=8, seed=0,
                         policy_kwargs=tiny(sequence_model))
    model.learn(16)  # an update, so the next rollout starts mid-episode with old memory
    _, callback = model._setup_learn(8, None, reset_num_timesteps=False)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    data = model.rollout_buffer.sequences()
    assert data.episode_starts[1:].sum() > 0  # episode boundaries inside the batch
    if sequence_model != "none":
        assert data.episode_starts[0].sum() < 2  # some env continues an episode …
        assert any(s.abs().sum() > 0 for s in data.initial_state)  # … from stored memory
    model.policy.set_training_mode(False)
    with torch.no_grad():
        values, log_prob, entropy = model.evaluate_rollout(data)
    assert torch.allclose(values, data.old_values, atol=TOL)
    assert torch.allclose(log_prob, data.old_log_prob, atol=TOL)
    assert torch.allclose(entropy, data.old_entropy, atol=TOL)
    model.policy.set_training_mode(True)  # dropout on: the check above is not vacuous
    if sequence_model == "transformer":
        with torch.no_grad():
            assert not torch.allclose(model.evaluate_rollout(data)[1], data.old_log_prob,
                                      atol=TOL)


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer", "none"])
def test_reinforce_training_replay_equals_rollout(sequence_model: str) -> None:
    model = REINFORCE("SequencePolicy", essgg_env(), n_episodes=4, seed=3,
                      policy_kwargs=tiny(sequence_model, critic=False))
    _, callback = model._setup_learn(10_000, None, reset_num_timesteps=True)
    # Two rollouts without an update: the second batch holds episodes begun in the first.
    model.collect_rollouts(model.env, callback, model.rollout_buffer, 0)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, 0)
    batch = model.rollout_buffer.batch()
    assert len(batch.lengths) >= 4 and batch.mask.sum() == batch.lengths.sum()
    assert len(set(batch.lengths.tolist())) > 1  # padding is exercised
    model.policy.set_training_mode(False)
    with torch.no_grad():
        log_prob, entropy = model.evaluate_batch(batch)
    assert torch.allclose(log_prob, batch.old_log_prob, atol=TOL)
    assert torch.allclose(entropy, batch.old_entropy, atol=TOL)


@pytest.mark.parametrize("on_policy", [True, False])
def test_reinforce_batches_are_on_policy_with_several_envs(on_policy: bool) -> None:
    """With 3 envs, episodes are running whenever a batch closes. On-policy batches drop them,
    so every batch's log-probs, replayed by the parameters about to be updated, equal those
    acted; carrying them over (``on_policy=False``) leaves steps acted one update earlier."""
    model = REINFORCE("SequencePolicy", essgg_env(3), n_episodes=2, seed=0, learning_rate=1e-2,
                      on_policy=on_policy, policy_kwargs=tiny("lstm", critic=False))
    _, callback = model._setup_learn(10_000, None)
    stale, skipped = [], 0
    for _ in range(5):
        model.collect_rollouts(model.env, callback, model.rollout_buffer, 0)
        batch = model.rollout_buffer.batch()
        model.policy.set_training_mode(False)
        with torch.no_grad():
            log_prob, _ = model.evaluate_batch(batch)
        stale.append(not torch.allclose(log_prob, batch.old_log_prob, atol=TOL))
        skipped += model.rollout_buffer.skipped_steps
        model.train()
    if on_policy:
        assert not any(stale) and skipped > 0
    else:
        assert any(stale) and skipped == 0


def test_reinforce_batches_complete_episodes_and_normalises_returns() -> None:
    np.testing.assert_allclose(discounted_returns(np.array([1.0, 0.0, 2.0]), 0.5),
                               [1.5, 1.0, 2.0])
    g = normalise_returns(torch.tensor([1.0, 2.0, 3.0, 6.0]))
    assert abs(float(g.mean())) < 1e-6 and abs(float(g.std(unbiased=False)) - 1) < 1e-5
    assert float(normalise_returns(torch.tensor([4.0]))) == 0.0  # one step: no NaN

    class Record(BaseCallback):
        """Every env's steps as the env returned them: per env, the rewards of its open episode
        and the (length, reward sum) of each completed one, in completion order."""

        def _on_step(self) -> bool:
            for i, (r, done) in enumerate(zip(self.locals["rewards"], self.locals["dones"],
                                              strict=True)):
                self.open[i].append(float(r))
                if done:
                    self.ended.append((len(self.open[i]), sum(self.open[i])))
                    self.open[i] = []
            return True

    model = REINFORCE("SequencePolicy", essgg_env(), n_episodes=3, seed=1,
                      policy_kwargs=tiny("none", critic=False))
    record = Record()
    record.open, record.ended = [[], []], []
    _, callback = model._setup_learn(10_000, record)  # budget far away: one whole batch
    model.collect_rollouts(model.env, callback, model.rollout_buffer, 0)
    model.train()
    batch = model.rollout_buffer.batch()
    # Exactly the episodes that ended during the rollout, each whole, step 0 first, in order.
    assert 3 <= len(record.ended) <= 4  # stopped on the step the 3rd ended (≤ 2 per step)
    assert batch.lengths.tolist() == [n for n, _ in record.ended]
    np.testing.assert_allclose(batch.episode_returns, [g for _, g in record.ended], atol=1e-6)
    open_steps = sum(len(steps) for steps in record.open)
    assert model.num_timesteps == batch.lengths.sum() + open_steps
    assert bool(batch.episode_starts[0].all()) and batch.episode_starts[1:].sum() == 0
    # G_t per episode, laid out step-major over the padded (T, N) grid.
    grid = torch.zeros(batch.mask.shape)
    grid[batch.mask] = batch.returns
    for j, episode in enumerate(model.rollout_buffer.complete):
        np.testing.assert_allclose(grid[:batch.lengths[j], j].numpy(),
                                   discounted_returns(episode["rewards"], model.gamma),
                                   rtol=1e-6)
        assert not grid[batch.lengths[j]:, j].any()


@pytest.mark.parametrize("sequence_model", ["lstm", "none"])
def test_a2c_bootstraps_at_truncation_only(sequence_model: str) -> None:
    raw: list[np.ndarray] = []

    class Raw(BaseCallback):
        def _on_step(self) -> bool:
            raw.append(np.array(self.locals["rewards"]))
            return True

    model = RecurrentA2C("SequencePolicy", make_vec_env(EndEnv, n_envs=2, seed=0), n_steps=8,
                         gamma=0.5, seed=0, policy_kwargs=tiny(sequence_model, essgg=False))
    _, callback = model._setup_learn(16, Raw(), reset_num_timesteps=True)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    bonus = model.rollout_buffer.rewards - np.stack(raw)  # γ·V(terminal) or 0
    ends = model.rollout_buffer.episode_starts[1:].astype(bool)  # step t ended an episode
    # Every env alternates terminate / truncate, so ends alternate zero / non-zero bonus.
    per_env = {i: bonus[:-1][ends[:, i], i] for i in range(2)}
    for vals in per_env.values():
        assert len(vals) >= 2
        nonzero = np.abs(vals) > 1e-7
        assert (nonzero[1:] != nonzero[:-1]).all()
    assert np.abs(bonus[:-1][~ends]).max() < 1e-7  # never inside an episode
    if sequence_model == "none":  # the bonus is γ·V(terminal obs) exactly
        obs = {"cue": torch.zeros(1, 3), "clock": torch.ones(1, 1)}
        with torch.no_grad():
            v = float(model.policy.predict_values(obs, (), torch.zeros(1)))
        assert np.allclose(np.abs(bonus[np.abs(bonus) > 1e-7]), abs(0.5 * v), atol=1e-5)


#: Δθ of two fixed-seed RecurrentA2C updates (CueEnv, 2 envs, n_steps 6, SGD lr 0.05) as the
#: code before the policy/buffer interface rework (commit 4892bcc) computed it: (sum, L1 norm,
#: L2 norm, Σ_i Δθ_i·sin i) over the policy's parameters in order.
A2C_UPDATE_BEFORE = {
    "lstm": (0.05873642225196818, 0.5924711719853804, 0.04906002902190089,
             -0.06314649123419853),
    "transformer": (-0.07457431200738032, 0.9508483279649722, 0.044062411870195786,
                    0.010779648264584647),
    "none": (0.09389661531440652, 0.4471647615546317, 0.048944566310215196,
             0.024950550991918133),
}


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer", "none"])
def test_a2c_update_equals_the_update_before_the_rework(sequence_model: str) -> None:
    # SGD, so that Δθ is the (clipped) gradient itself, not Adam's sign-like first steps.
    kwargs = dict(tiny(sequence_model, False, 16), optimizer_class=torch.optim.SGD,
                  optimizer_kwargs={})
    model = RecurrentA2C("SequencePolicy", make_vec_env(CueEnv, n_envs=2, seed=0), n_steps=6,
                         learning_rate=0.05, seed=0, device="cpu", policy_kwargs=kwargs)
    before = torch.cat([p.detach().flatten().clone() for p in model.policy.parameters()])
    model.learn(24)
    assert model._n_updates == 2
    after = torch.cat([p.detach().flatten() for p in model.policy.parameters()])
    delta = (after - before).double()
    weights = torch.sin(torch.arange(len(delta), dtype=torch.float64))
    got = (float(delta.sum()), float(delta.abs().sum()), float(delta.norm()),
           float(delta @ weights))
    assert got == pytest.approx(A2C_UPDATE_BEFORE[sequence_model], abs=1e-5)


@pytest.mark.parametrize("sequence_model", ["lstm", "transformer"])
def test_a2c_update_equals_a_plain_computation(sequence_model: str) -> None:
    """n-step returns written out, then SB3 A2C's loss, clip and step by hand on a copy."""
    gamma, vf_coef, ent_coef = 0.9, 0.7, 0.05
    kwargs = dict(tiny(sequence_model, False, 16), dropout=0.0,
                  optimizer_class=torch.optim.SGD, optimizer_kwargs={})
    model = RecurrentA2C("SequencePolicy", make_vec_env(EndEnv, n_envs=2, seed=0), n_steps=5,
                         gamma=gamma, vf_coef=vf_coef, ent_coef=ent_coef, learning_rate=0.05,
                         seed=0, device="cpu", policy_kwargs=kwargs)
    model.learn(10)  # an update, so that this rollout starts from non-zero memory
    _, callback = model._setup_learn(10, None, reset_num_timesteps=False)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    buf, ref = model.rollout_buffer, copy.deepcopy(model.policy)
    with torch.no_grad():  # R_T = V(s_T) unless the last step ended its episode
        last = ref.predict_values(obs_as_tensor(model._last_obs, "cpu"), model._last_seq_state,
                                  torch.as_tensor(model._last_episode_starts).float()).flatten()
    ends = np.vstack([buf.episode_starts[1:], model._last_episode_starts[None]])
    returns = np.zeros_like(buf.rewards)
    following = last.numpy()
    for t in range(4, -1, -1):
        following = buf.rewards[t] + gamma * (1.0 - ends[t]) * following
        returns[t] = following
    np.testing.assert_allclose(buf.returns, returns, rtol=1e-5, atol=1e-6)
    data = buf.sequences()
    values, log_prob, entropy = ref.evaluate_actions(data.observations, data.actions,
                                                     data.initial_state, data.episode_starts)
    target = torch.as_tensor(returns).flatten()
    advantage = target - torch.as_tensor(buf.values).flatten()
    loss = (-(advantage * log_prob).mean() + vf_coef * (target - values.flatten()).square().mean()
            - ent_coef * entropy.mean())
    ref.optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(ref.parameters(), 0.5)
    ref.optimizer.step()
    model.train()
    for (name, a), b in zip(model.policy.named_parameters(), ref.parameters(), strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5, msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["recurrent_a2c", "reinforce"])
@pytest.mark.parametrize("sequence_model", ["lstm", "transformer"])
def test_learns_memory_task(algo: str, sequence_model: str) -> None:
    env = make_vec_env(CueEnv, n_envs=8, seed=0)
    kwargs = dict(learning_rate=3e-3, ent_coef=0.01, seed=0,
                  policy_kwargs=dict(tiny(sequence_model, False, 32), dropout=0.0))
    model = (RecurrentA2C("SequencePolicy", env, n_steps=6, **kwargs) if algo == "recurrent_a2c"
             else REINFORCE("SequencePolicy", env, n_episodes=16,
                            **dict(kwargs, policy_kwargs=dict(tiny(sequence_model, False, 32,
                                                                   critic=False),
                                                              dropout=0.0))))
    before = mean_return(model)
    model.learn(6000)
    after = mean_return(model)
    assert before < 0.5 and after > 0.9, (before, after)


@pytest.mark.slow
def test_feed_forward_cannot_solve_memory_task() -> None:
    env = make_vec_env(CueEnv, n_envs=8, seed=0)
    model = RecurrentA2C("SequencePolicy", env, n_steps=6, learning_rate=3e-3, ent_coef=0.01,
                         seed=0, policy_kwargs=tiny("none", False, 32))
    model.learn(6000)
    assert mean_return(model) < 0.5  # the task needs memory: chance is 1/3


@pytest.mark.parametrize("algo", [RecurrentA2C, REINFORCE])
def test_save_load_round_trip(algo, tmp_path) -> None:
    extra = dict(n_steps=4) if algo is RecurrentA2C else dict(n_episodes=2)
    model = algo("SequencePolicy", essgg_env(1), seed=0,
                 policy_kwargs=tiny("transformer", critic=algo is RecurrentA2C), **extra)
    model.learn(8)
    model.save(tmp_path / "m.zip")
    loaded = algo.load(tmp_path / "m.zip", env=essgg_env(1))
    env = gym.make("ESSGG-v0", **ESSGG_KWARGS)
    obs, _ = env.reset(seed=3)
    s1 = s2 = None
    for step in range(4):
        a1, s1 = model.predict(obs, state=s1, episode_start=np.array([step == 0]),
                               deterministic=True)
        a2, s2 = loaded.predict(obs, state=s2, episode_start=np.array([step == 0]),
                                deterministic=True)
        assert np.array_equal(a1, a2) and all(np.allclose(x, y) for x, y in zip(s1, s2,
                                                                               strict=True))
        obs, *_ = env.step(a1)
    before = [p.detach().clone() for p in loaded.policy.parameters()]
    loaded.learn(8)  # training continues after loading
    assert loaded._n_updates > model._n_updates
    assert any(not torch.equal(a, b) for a, b in zip(before, loaded.policy.parameters(),
                                                     strict=True))


ZOO_CONF = '''
hyperparams = {"ESSGG-v0": {
    "policy": "SequencePolicy", "n_timesteps": 1000, "n_envs": 2, %(algo_kwargs)s,
    "learning_rate": 1e-4, "max_grad_norm": 0.5,
    "policy_kwargs": %(policy_kwargs)r,
    "env_kwargs": {"scenes": ["FloorPlan4"], "observe_rgb": False, "max_steps": 8},
    "callback": "sb3_essgg.callbacks.EpisodeMetricsCallback",
}}
'''
ZOO_RUN = ("import sys, sb3_essgg.zoo, train; sb3_essgg.zoo.register_zoo(); "
           "sys.argv = ['train.py', *sys.argv[1:]]; train.main()")


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "sequence_model", "algo_kwargs"), [
    ("recurrent_a2c", "transformer", '"n_steps": 8, "ent_coef": 0.03, "vf_coef": 1.0'),
    ("reinforce", "lstm", '"n_episodes": 4'),
])
def test_zoo_trains_logs_and_evaluates(algo, sequence_model, algo_kwargs, tmp_path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from sb3_essgg import evaluate

    conf = tmp_path / "conf.py"
    conf.write_text(ZOO_CONF % dict(algo_kwargs=algo_kwargs,
                                    policy_kwargs=tiny(sequence_model,
                                                       critic=algo == "recurrent_a2c")))
    cmd = [sys.executable, "-c", ZOO_RUN, "--algo", algo, "--env", "ESSGG-v0", "-n", "64",
           "-f", str(tmp_path / "logs"), "--seed", "0", "--conf-file", str(conf),
           "-tb", str(tmp_path / "tb"), "--log-interval", "1", "--num-threads", "1"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert (experiment_dir(tmp_path / "logs", algo) / "ESSGG-v0.zip").is_file()
    events = EventAccumulator(str(next((tmp_path / "tb").rglob("events.out.*")).parent))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    expected = {"train/policy_loss", "train/entropy", "rollout/node_recall_mean",
                "rollout/steps_mean", "essgg/node_recall"}
    if algo == "recurrent_a2c":
        expected |= {"train/value_loss", "train/explained_variance"}
    assert expected <= tags, expected - tags
    register_zoo()
    results = evaluate.main(["--algo", algo, "-f", str(tmp_path / "logs"), "--scenes",
                             "FloorPlan14", "--episodes", "2", "--max-steps", "5"])
    assert results["every_step"][algo]["summary"]["overall"]["episodes"] == 2


def test_short_runs_log_by_steps_and_reinforce_stops_at_its_budget(tmp_path):
    """A 400-step RecurrentA2C run (10 rollouts of 40) still writes its scalars; REINFORCE's
    last batch ends at the step budget instead of running past it."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    a2c = RecurrentA2C("SequencePolicy", essgg_env(1), n_steps=40, seed=0,
                       policy_kwargs=tiny("lstm"), tensorboard_log=str(tmp_path / "tb"))
    a2c.learn(400)
    events = EventAccumulator(str(next((tmp_path / "tb").rglob("events.out.tfevents.*")).parent))
    events.Reload()
    steps = [e.step for e in events.Scalars("train/policy_loss")]
    assert steps == [400], steps  # auto interval: round(1000 / 40) = 25 rollouts, + the end
    reinforce = REINFORCE("SequencePolicy", essgg_env(2), n_episodes=50, seed=0,
                          policy_kwargs=tiny("lstm", critic=False))
    reinforce.learn(30)
    assert 30 <= reinforce.num_timesteps <= 31  # one step of 2 envs may cross the budget
    assert reinforce._n_updates == 1  # trained on the episodes completed within the budget
