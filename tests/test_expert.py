"""The oracle expert: navigation, viewpoint cover, MMAS vs exact paths, and the expert itself."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401
from sb3_essgg.agents import RandomWalkAgent
from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState
from sb3_essgg.envs.motion import next_pose
from sb3_essgg.expert.aco import (
    aco_path,
    brute_force_path,
    held_karp_path,
    local_search_path,
    path_length,
    reference_path,
)
from sb3_essgg.expert.cover import greedy_cover, pose_gains
from sb3_essgg.expert.expert import ExpertAgent, LookaheadWeights
from sb3_essgg.expert.navigation import UNREACHABLE, grid_graph
from sb3_essgg.scenes.catalog import SPLITS, load_scene
from sb3_essgg.scenes.scene import save_scene

SMALL = ("FloorPlan4", "FloorPlan11", "FloorPlan14")


def make(scene: str, max_steps: int = 200, **kw) -> gym.Env:
    return gym.make("ESSGG-v0", scenes=scene, observe_rgb=False, max_steps=max_steps, **kw)


def run(env: gym.Env, agent, scene: str, pose) -> tuple[list[float], bool, list]:
    obs, info = env.reset(options={"scene": scene, "pose": pose})
    recalls, actions, done, terminated = [info["node_recall"]], [], False, False
    while not done:
        a, _ = agent.predict(obs, deterministic=True)
        actions.append(tuple(int(x) for x in a))
        obs, _, terminated, truncated, info = env.step(a)
        recalls.append(info["node_recall"])
        done = terminated or truncated
    return recalls, terminated, actions


def starts(scene_name: str, n: int, seed: int = 0) -> list[tuple[float, float, int]]:
    scene = load_scene(scene_name)
    rng = np.random.default_rng(seed)
    return [scene.pose(int(p)) for p in rng.integers(scene.n_poses, size=n)]


# -- navigation ---------------------------------------------------------------------------------
def test_bfs_distances_floorplan1_by_hand_and_properties():
    scene = load_scene("FloorPlan1")
    g = grid_graph(scene)
    d = g.distances
    a = scene.position_index(-1.0, 1.0)
    assert d[a, scene.position_index(-1.0, 1.25)] == 1
    assert d[a, scene.position_index(-1.25, 1.0)] == 1
    assert scene.position_index(-0.75, 1.0) == -1  # not reachable, so not a neighbour of a
    assert -1 in g.neighbours[a].tolist() and len(set(g.neighbours[a].tolist()) - {-1}) == 3
    # Up the x = -1.0 corridor 3 moves, 2 to the right, 1 up: 6 moves.
    assert d[scene.position_index(-1.0, 0.5), scene.position_index(-0.5, 1.5)] == 6
    assert np.array_equal(d, d.T) and np.all(np.diag(d) == 0) and d.max() < UNREACHABLE
    # Triangle inequality over all triples, and never shorter than the Manhattan distance.
    assert np.all(d[:, None, :] <= d[:, :, None] + d[None, :, :])
    manhattan = np.abs(g.cells[:, None, :] - g.cells[None, :, :]).sum(axis=2)
    assert np.all(d >= manhattan) and np.array_equal(d == 1, manhattan == 1)
    for src in (0, a, scene.n_positions - 1):
        assert np.array_equal(g.bfs(src), d[src])
    path = g.shortest_path(scene.position_index(-1.0, 0.5), scene.position_index(-0.5, 1.5))
    assert len(path) == 7 and all(d[p, q] == 1 for p, q in zip(path, path[1:], strict=False))
    # Pose distance: 1 move but 2 rotations → 2 steps (a step moves and turns at most 90°).
    p0, p1 = scene.pose_index(-1.0, 1.0, 0), scene.pose_index(-1.0, 1.25, 180)
    assert g.pose_distances([p0], [p1])[0, 0] == 2
    assert g.pose_distances([p0], [scene.pose_index(-1.0, 1.25, 90)])[0, 0] == 1


def test_next_pose_matches_the_env():
    env = make("FloorPlan4", max_steps=300).unwrapped
    env.reset(seed=3)
    scene = env.scene
    rng = np.random.default_rng(0)
    for _ in range(300):
        x, z, h = env.trajectory[-1]
        move, rot = int(rng.integers(5)), int(rng.integers(3))
        if move == rot == 0:
            continue
        cell, k, ok = next_pose(scene, scene.cell(x, z), h // 90, move, rot)
        _, _, _, _, info = env.step(np.array([move, rot]))
        assert info["move_success"] == ok
        assert info["pose"] == scene.pose(scene.position_index_of_cell(cell) * 4 + k)


# -- cover --------------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", VISIBILITY_MODES)
def test_pose_gains_equal_simulated_integration(mode):
    scene = load_scene("FloorPlan11")
    rng = np.random.default_rng(1)
    state = GraphState(scene, visibility_update=mode)
    for p in rng.integers(scene.n_poses, size=6):
        state.integrate(int(p))
    gains = pose_gains(state)
    for p in list(rng.integers(scene.n_poses, size=25)) + list(np.flatnonzero(
            state.visited_poses)):
        sim = state.copy()
        sim.integrate(int(p))
        want = np.sum(np.minimum(sim.V, 0.8) - np.minimum(state.V, 0.8))
        assert gains[p] == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("scene_name", SPLITS["all"])
def test_cover_sees_every_object(scene_name):
    scene = load_scene(scene_name)
    for mode in ("every_step", "once_per_position"):
        cover = greedy_cover(GraphState(scene, visibility_update=mode))
        assert cover.complete and 1 <= len(cover) <= 15
        assert len(set(cover.poses.tolist())) == len(cover) and np.all(cover.gains > 0)
        replay = GraphState(scene, visibility_update=mode)  # integrate the picks afresh
        for p in cover.poses:
            replay.integrate(int(p))
        assert np.all(replay.V >= 0.8) and replay.node_recall == 1.0
        # Greedy: the first pick is the best single view of the empty state.
        best_single = pose_gains(GraphState(scene, visibility_update=mode)).max()
        assert cover.gains[0] == pytest.approx(best_single)


def test_cover_respects_allowed_and_reports_incomplete():
    scene = load_scene("FloorPlan4")
    allowed = np.zeros(scene.n_poses, dtype=bool)
    allowed[:8] = True  # two positions only: cannot see everything
    cover = greedy_cover(GraphState(scene), allowed)
    assert not cover.complete and set(cover.poses.tolist()) <= set(range(8))


# -- paths --------------------------------------------------------------------------------------
def test_held_karp_equals_brute_force():
    rng = np.random.default_rng(0)
    for _ in range(25):
        n = int(rng.integers(1, 9))
        pts = rng.integers(0, 12, size=(n, 2))
        d = np.abs(pts[:, None] - pts[None]).sum(axis=2).astype(float)
        d += rng.integers(0, 3, size=(n, n))  # not a metric: DP must not rely on it
        d = np.triu(d, 1) + np.triu(d, 1).T
        start = int(rng.integers(n))
        path, length = held_karp_path(d, start)
        _, brute = brute_force_path(d, start)
        assert length == pytest.approx(brute) == pytest.approx(path_length(d, path))
        assert path[0] == start and sorted(path.tolist()) == list(range(n))
        assert local_search_path(d, start)[1] >= brute - 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("scene_name", SPLITS["all"])
def test_aco_within_5_percent_of_exact_on_every_scene(scene_name):
    """Thesis-default MMAS (ants max(10, N), iterations max(200, 20N)) from two start poses."""
    scene = load_scene(scene_name)
    cover = greedy_cover(GraphState(scene))
    g = grid_graph(scene)
    for i, start in enumerate(np.random.default_rng(0).integers(scene.n_poses, size=2)):
        nodes = np.concatenate([[start], cover.poses])
        d = g.pose_distances(nodes, nodes).astype(float)
        path, length = aco_path(d, 0, seed=i)
        exact, exact_len, method = reference_path(d, 0)
        assert method == "exact"
        assert path[0] == 0 and sorted(path.tolist()) == list(range(len(nodes)))
        assert length == pytest.approx(path_length(d, path))
        assert exact_len <= length <= 1.05 * exact_len


def test_aco_and_local_search_on_a_larger_instance():
    rng = np.random.default_rng(5)
    pts = rng.integers(0, 30, size=(22, 2))
    d = np.abs(pts[:, None] - pts[None]).sum(axis=2).astype(float)
    ls_path, ls_len = local_search_path(d, 0, restarts=10)
    aco, aco_len = aco_path(d, 0, n_iterations=150, seed=0)  # capped for speed (default 440)
    assert sorted(ls_path.tolist()) == list(range(22)) and ls_path[0] == 0
    assert aco_len <= 1.05 * ls_len
    assert aco_path(d, 0, n_iterations=30, seed=1)[0].tolist() == \
        aco_path(d, 0, n_iterations=30, seed=1)[0].tolist()  # seeded → deterministic
    with pytest.raises(ValueError):
        held_karp_path(d, 0)  # 21 non-start nodes: too many for the DP


# -- expert -------------------------------------------------------------------------------------
@pytest.mark.parametrize("scene_name", SMALL)
def test_expert_reaches_full_recall_and_stops(scene_name):
    env = make(scene_name, max_steps=200)
    for pose in starts(scene_name, 3):
        recalls, terminated, actions = run(env, ExpertAgent(env, seed=0), scene_name, pose)
        assert recalls[-1] == 1.0 and terminated and actions[-1] == (0, 0)
        assert recalls.index(1.0) == len(actions) - 1  # Stops right after full coverage
        assert len(actions) <= 40


@pytest.mark.slow
def test_expert_beats_random_walk_at_40_steps():
    expert_r, random_r = [], []
    for scene_name in SMALL:
        env = make(scene_name, max_steps=40)
        walker = RandomWalkAgent(seed=0)
        for pose in starts(scene_name, 4, seed=1):
            expert_r.append(run(env, ExpertAgent(env, seed=0), scene_name, pose)[0][-1])
            random_r.append(run(env, walker, scene_name, pose)[0][-1])
    assert np.mean(expert_r) >= 0.97 and np.mean(expert_r) >= np.mean(random_r) + 0.4


def test_expert_is_deterministic_and_drives_every_mode():
    for mode in VISIBILITY_MODES:
        env = make("FloorPlan4", max_steps=60, visibility_update=mode)
        pose = starts("FloorPlan4", 1, seed=2)[0]
        r1, _, a1 = run(env, ExpertAgent(env, seed=7), "FloorPlan4", pose)
        r2, _, a2 = run(env, ExpertAgent(env, seed=7), "FloorPlan4", pose)
        assert a1 == a2 and r1[-1] == 1.0


def test_lookahead_scores_simulated_states():
    """Regression for the thesis bug (gain read from the unsimulated env → equal scores)."""
    env = make("FloorPlan11")
    obs, _ = env.reset(options={"scene": "FloorPlan11", "pose": starts("FloorPlan11", 1)[0]})
    gain_only = LookaheadWeights(gain=1.0, seen=0.0, new_view=0.0, progress=0.0, heading=0.0,
                                 discount=0.0, finish=0.0)
    agent = ExpertAgent(env, seed=0, weights=gain_only)
    agent.predict(obs)
    gs = env.unwrapped.state
    before = gs.V.copy()
    scores = agent.score_actions(gs, agent.current_pose())
    assert np.array_equal(gs.V, before)  # scoring simulates on copies
    assert len(set(np.round(list(scores.values()), 9))) >= 3
    # Each first action's gain equals what the env really does on that step.
    for action in [(1, 0), (0, 1), (0, 2), (3, 2), (2, 1)]:
        real = make("FloorPlan11")
        real.reset(options={"scene": "FloorPlan11", "pose": env.unwrapped.trajectory[-1]})
        v0 = real.unwrapped.state.V.copy()
        real.step(np.array(action))
        v1 = real.unwrapped.state.V
        want = np.sum(np.minimum(v1, 0.8) - np.minimum(v0, 0.8))
        assert scores[action] == pytest.approx(want, abs=1e-12)


def test_expert_stops_when_nothing_can_be_added(tmp_path):
    """An object no pose sees: the expert sees all the others, then Stops (no endless search)."""
    scene = load_scene("FloorPlan4")
    keep = scene.vis_objects != 0
    counts = np.diff(scene.vis_indptr)
    pose_of = np.repeat(np.arange(scene.n_poses), counts)
    new_counts = np.bincount(pose_of[keep], minlength=scene.n_poses)
    blind = dataclasses.replace(
        scene, vis_indptr=np.concatenate([[0], np.cumsum(new_counts)]).astype(np.int32),
        vis_objects=scene.vis_objects[keep], vis_values=scene.vis_values[keep], source=None)
    path = save_scene(blind, tmp_path / "Blind4.scene.npz")
    env = make(str(path), max_steps=200)
    recalls, terminated, actions = run(env, ExpertAgent(env), "FloorPlan4",
                                       starts("FloorPlan4", 1)[0])
    n = scene.n_objects
    assert terminated and actions[-1] == (0, 0) and len(actions) < 100
    assert recalls[-1] == pytest.approx((n - 1) / n)


def test_expert_refuses_batched_observations():
    env = make("FloorPlan4")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="batched"):
        ExpertAgent(env).predict({"pose": np.zeros((2, 4), np.float32)})
