"""The frontier explorer: runs everywhere, reads only observations, beats the equal-length
random walk, handles failed moves, batches like single envs, respects its budget."""

from __future__ import annotations

import builtins
import contextlib
import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.agents import FrontierExplorerAgent, RandomWalkAgent, stop_prob_for_mean_length
from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.envs.graph_state import GraphState
from sb3_essgg.envs.motion import AHEAD, MOVE_OFFSET
from sb3_essgg.experiments.episodes import run_episodes
from sb3_essgg.scenes.catalog import SPLITS
from sb3_essgg.scenes.scene import Scene

HIDDEN = {f.name for f in dataclasses.fields(Scene)}


def _env(scenes: str = "train", **kw) -> gym.Env:
    return gym.make("ESSGG-v0", scenes=scenes, observe_rgb=False, **kw)


@contextlib.contextmanager
def _withheld(monkeypatch: pytest.MonkeyPatch):
    """While active, any read of a Scene's data, of the env's or GraphState's attributes, any
    file open and any np.load raises — the agent can use its argument only."""

    def scene_get(self, name):
        if name in HIDDEN or name.startswith("_cell"):
            raise AssertionError(f"the agent read hidden scene data Scene.{name}")
        return object.__getattribute__(self, name)

    def forbidden(what):
        def fail(*a, **k):
            raise AssertionError(f"the agent called {what}")
        return fail

    with monkeypatch.context() as m:
        m.setattr(Scene, "__getattribute__", scene_get)
        m.setattr(ESSGGEnv, "__getattribute__", forbidden("an ESSGGEnv attribute"))
        m.setattr(GraphState, "__getattribute__", forbidden("a GraphState attribute"))
        m.setattr(builtins, "open", forbidden("open()"))
        m.setattr(np, "load", forbidden("np.load()"))
        yield


class _Guarded:
    """Runs an agent's predict with the scene data withheld; copies the observation so the
    agent holds nothing the env owns."""

    def __init__(self, agent, monkeypatch):
        self.agent, self.mp = agent, monkeypatch

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        obs = {k: np.array(v, copy=True) for k, v in obs.items()}
        with _withheld(self.mp):
            return self.agent.predict(obs, state, episode_start, deterministic)


def test_runs_on_every_kitchen_and_never_reads_hidden_scene_data(monkeypatch):
    for name in SPLITS["all"]:
        env = _env(name, max_steps=12)
        guarded = run_episodes(env, _Guarded(FrontierExplorerAgent(seed=0), monkeypatch), 1,
                               seed=3)
        plain = run_episodes(env, FrontierExplorerAgent(seed=0), 1, seed=3)
        # Same episode whether or not the data is withheld: the agent never needed it.
        assert guarded[0]["recalls"] == plain[0]["recalls"], name
        assert 0 < guarded[0]["steps"] <= 12 and guarded[0]["node_recall"] > 0.2
    # The guard itself bites: an agent that peeks at the env, or at a scene it kept, fails.
    env = _env("FloorPlan1", max_steps=3)

    class Peek(FrontierExplorerAgent):
        def __init__(self, look):
            super().__init__(seed=0)
            self.look = look

        def predict(self, obs, state=None, episode_start=None, deterministic=False):
            _ = self.look()
            return super().predict(obs, state, episode_start, deterministic)

    scene, path = env.unwrapped.scene, env.unwrapped.scene.source
    with pytest.raises(AssertionError, match="ESSGGEnv attribute"):
        run_episodes(env, _Guarded(Peek(lambda: env.unwrapped.scene), monkeypatch), 1, seed=0)
    with pytest.raises(AssertionError, match="Scene.vis_values"):
        run_episodes(env, _Guarded(Peek(lambda: scene.vis_values), monkeypatch), 1, seed=0)
    with pytest.raises(AssertionError, match="open"):
        run_episodes(env, _Guarded(Peek(lambda: open(path)), monkeypatch), 1, seed=0)


def test_beats_the_random_walk_of_equal_length_on_training_kitchens():
    env = _env("train", max_steps=40)
    front = run_episodes(env, FrontierExplorerAgent(budget=20, seed=0), 40, seed=11)
    steps = np.mean([r["steps"] for r in front])
    assert steps == 20
    walk = RandomWalkAgent(stop_prob=stop_prob_for_mean_length(steps, 40), seed=0)
    rand = run_episodes(env, walk, 40, seed=11)
    f, r = (np.mean([e["node_recall"] for e in x]) for x in (front, rand))
    # Measured: 0.895 vs 0.615 here; the difference is 0.25–0.28 with env seeds 12, 13, 14.
    assert f > r + 0.2, (f, r)


def _fake_obs(env: gym.Env) -> dict:
    obs, _ = env.reset(seed=0)
    for k in obs:
        if k.endswith("_mask"):
            obs[k][:] = 0
    return obs


def test_blocked_moves_are_not_retried_and_it_stops_when_boxed_in():
    """A pose from which every move fails (the pose never changes): the agent tries each
    neighbour cell at most once, looks around, then Stops: nothing unexplored is reachable.
    (A large explore_weight makes even the small new view of a neighbour cell worth a try.)"""
    obs = _fake_obs(_env("FloorPlan1"))
    agent, state, start = FrontierExplorerAgent(seed=0, explore_weight=50.0), None, True
    heading, tried = 0, []
    for _ in range(30):
        obs["pose"][:] = [1.0, -0.5, np.sin(heading * np.pi / 2), np.cos(heading * np.pi / 2)]
        (move, rot), state = agent.predict(obs, state, np.array([start]))
        start = False
        if move == 0 and rot == 0:
            break
        if move:
            tried.append(AHEAD[(heading + MOVE_OFFSET[int(move)]) % 4])
        heading = (heading + (0, -1, 1)[int(rot)]) % 4
        obs["last_action"] = np.int64(move * 3 + rot)
    else:
        pytest.fail("never stopped although every move failed")
    assert len(tried) == len(set(tried)) == 4, tried  # each blocked neighbour once


def test_real_walls_are_hit_at_most_once_per_cell():
    env = _env("train", max_steps=40)
    agent = FrontierExplorerAgent(budget=40, seed=0)
    for ep in range(6):
        obs, info = env.reset(seed=ep)
        state, start, failed = None, np.array([True]), []
        done = False
        while not done:
            x, z, h = info["pose"]
            action, state = agent.predict(obs, state, start)
            start[:] = False
            obs, _, term, trunc, info = env.step(action)
            if action[0] and not info["move_success"]:
                dx, dz = AHEAD[(h // 90 + MOVE_OFFSET[int(action[0])]) % 4]
                failed.append((round(x / 0.25) + dx, round(z / 0.25) + dz))
            done = term or trunc
        assert len(failed) == len(set(failed)), (ep, failed)


def test_batch_predict_equals_per_env_predict():
    n = 3
    venv = make_vec_env("ESSGG-v0", n_envs=n, seed=5,
                        env_kwargs={"scenes": "train", "observe_rgb": False, "max_steps": 15})
    batch_agent = FrontierExplorerAgent(budget=12, seed=2)
    singles = [FrontierExplorerAgent(budget=12, seed=2) for _ in range(n)]
    obs = venv.reset()
    state, starts = None, np.ones(n, bool)
    single_states = [None] * n
    for _ in range(30):
        actions, state = batch_agent.predict(obs, state, starts)
        for i in range(n):
            a, single_states[i] = singles[i].predict({k: v[i] for k, v in obs.items()},
                                                     single_states[i], starts[i:i + 1])
            np.testing.assert_array_equal(a, actions[i])
        assert actions.shape == (n, 2) and state.shape == (n,)
        obs, _, starts, _ = venv.step(actions)
    venv.close()


def test_budget_is_respected_and_validated():
    env = _env("train", max_steps=40)
    short = run_episodes(env, FrontierExplorerAgent(budget=7, seed=0), 5, seed=0)
    assert [r["steps"] for r in short] == [7] * 5
    capped = run_episodes(env, FrontierExplorerAgent(budget=100, seed=0), 3, seed=0)
    assert [r["steps"] for r in capped] == [40] * 3
    with pytest.raises(ValueError, match="budget"):
        FrontierExplorerAgent(budget=0)
