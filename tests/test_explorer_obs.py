"""ExplorerObservation: hand-checked map contents, and only observed data used."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from poses import blocked_ahead

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.explorer_obs import (
    KITCHEN_SPAN_M,
    MAP_CHANNELS,
    SCALARS,
    ExplorerObservation,
)
from sb3_essgg.envs.explorer_reward import RecallReward

R = 5
CH = {name: i for i, name in enumerate(MAP_CHANNELS)}


def make(scene: str = "FloorPlan1", **kwargs) -> ExplorerObservation:
    return ExplorerObservation(gym.make("ESSGG-v0", scenes=scene, observe_rgb=False),
                               radius=R, view_depth=2, **kwargs)


def test_hand_checked_short_episode():
    env = make()
    obs, _ = env.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
    m = obs["map"]
    assert m.shape == (len(MAP_CHANNELS), 2 * R + 1, 2 * R + 1)
    assert env.observation_space.contains(obs)
    # Only the start cell is visited, looked at facing the current heading.
    assert m[CH["visited"]].sum() == 1 and m[CH["visited"], R, R] == 1
    assert m[CH["looked_ahead"], R, R] == 1 and m[CH["looked_back"]].sum() == 0
    # The view cone (90°, radius 2 cells) lies ahead: (forward, right) = (0, 0), (1, -1 … 1),
    # (2, 0) — (2, ±1) is 2.24 cells away.
    expected = np.zeros((2 * R + 1, 2 * R + 1), dtype=bool)
    expected[R, R] = expected[R - 1, R - 1: R + 2] = expected[R - 2, R] = True
    assert np.array_equal(m[CH["in_view"]] > 0, expected)
    assert obs["scalars"][len(SCALARS) + 15] == 1  # last action START
    # Facing 180° (−z), MoveAhead goes to z = 0.75: the start cell is now right behind.
    obs, *_ = env.step(np.array([1, 0]))
    m = obs["map"]
    assert m[CH["visited"], R + 1, R] == 1 and m[CH["visited"], R, R] == 1
    assert m[CH["looked_ahead"], R + 1, R] == 1
    # Turn right: heading 270° (−x); the start cell (+z of here) is now on the right.
    obs, *_ = env.step(np.array([0, 2]))
    m = obs["map"]
    assert m[CH["visited"]].sum() == 2 and m[CH["visited"], R, R + 1] == 1
    # Here: looked at 180° (now "left") and 270° (now "ahead"); the start cell at 180°.
    assert m[CH["looked_ahead"], R, R] == 1 and m[CH["looked_left"], R, R] == 1
    assert m[CH["looked_left"], R, R + 1] == 1 and m[CH["looked_ahead"], R, R + 1] == 0
    assert obs["scalars"][0] == pytest.approx(2 / 40)
    # Objects: the seen / under-seen layers count the GSSG's nodes (cells in the window).
    st = env.unwrapped.state
    n_seen = int((st.V[st.known] >= 0.8).sum())
    assert obs["scalars"][1] == pytest.approx(len(st.node_order) / 100)
    assert obs["scalars"][2] == pytest.approx(n_seen / len(st.node_order))
    assert m[CH["seen_objects"]].sum() * 3 <= n_seen + 1e-5
    assert m[CH["blocked"]].sum() == 0


def test_failed_move_marks_blocked_cell_ahead():
    env = make()
    x, z, k, c = blocked_ahead(env.unwrapped.scene)
    obs, _ = env.reset(options={"pose": (x, z, 90 * k)})
    obs, _, _, _, info = env.step(np.array([1, 0]))
    assert not info["move_success"]
    m = obs["map"]
    assert m[CH["blocked"]].sum() == 1 and m[CH["blocked"], R - 1, R] == 1
    assert m[CH["visited"]].sum() == 1 and obs["scalars"][4] == 0  # move_ok
    assert obs["scalars"][5] == 1  # same pose again: a revisit


class _Replay(gym.Env):
    """Plays back recorded observations / infos: no scene, no hidden data at all."""

    def __init__(self, space: gym.spaces.Dict, frames: list, max_steps: int) -> None:
        self.observation_space, self.frames, self.max_steps = space, frames, max_steps
        self.action_space = gym.spaces.MultiDiscrete([5, 3])

    def reset(self, **kwargs):
        self.i = 0
        return self.frames[0][0], self.frames[0][1]

    def step(self, action):
        self.i += 1
        obs, info = self.frames[self.i]
        return obs, 0.0, False, self.i == len(self.frames) - 1, info


def test_map_uses_only_observations():
    env = make("FloorPlan5")
    rng = np.random.default_rng(3)
    obs, info = env.env.reset(seed=1)
    frames, actions = [(obs, info)], []
    for _ in range(25):
        a = np.array([rng.integers(0, 5), rng.integers(1, 3)])
        obs, _, _, _, info = env.env.step(a)
        frames.append((obs, info))
        actions.append(a)
    live = make("FloorPlan5")
    replay = ExplorerObservation(_Replay(env.env.observation_space, frames, 40), radius=R,
                                 view_depth=2)
    a_obs, _ = live.reset(seed=1)
    b_obs, _ = replay.reset()
    for a in actions:
        assert all(np.array_equal(a_obs[k], b_obs[k]) for k in a_obs)
        a_obs, *_ = live.step(a)
        b_obs, *_ = replay.step(a)
    assert all(np.array_equal(a_obs[k], b_obs[k]) for k in a_obs)
    assert a_obs["map"][CH["visited"]].sum() > 1


def test_bad_arguments():
    base = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    with pytest.raises(ValueError, match="radius"):
        ExplorerObservation(base, radius=0)
    with pytest.raises(ValueError, match="rho"):
        RecallReward(base, rho=-1)


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(view_depth=100_000), r"view_depth=100000: .* \[0, 40\] .*largest kitchen"),
    (dict(view_depth=-1), r"view_depth=-1: .* \[0, 40\]"),
    (dict(radius=41), r"radius=41: .* \[1, 40\]"),
    (dict(radius=100_000), r"radius=100000: .* \[1, 40\]"),
    (dict(radius=2.5), r"radius=2.5: expected a whole number"),
    (dict(grid_size=0.01), r"grid_size=0.01: .* \[0.15625, 1\]"),
    (dict(grid_size=float("inf")), r"grid_size=inf"),
    (dict(grid_size=0.5, radius=21), r"radius=21: .* \[1, 20\]"),  # 20 cells of 0.5 m
])
def test_sizes_are_bounded_with_a_named_error(kwargs, message):
    base = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    with pytest.raises(ValueError, match=message):
        ExplorerObservation(base, **kwargs)


def test_the_largest_allowed_sizes_cover_the_largest_kitchen():
    from sb3_essgg.scenes.catalog import list_scenes, load_scene

    spans = [np.ptp(np.concatenate([s.grid_xz, s.positions[:, [0, 2]]]), axis=0).max()
             for s in map(load_scene, list_scenes())]
    assert 7.5 < max(spans) <= KITCHEN_SPAN_M  # FloorPlan7 / 9 / 13 exceed ±4 m
    env = ExplorerObservation(gym.make("ESSGG-v0", scenes="FloorPlan7", observe_rgb=False),
                              radius=40, view_depth=40)
    obs, _ = env.reset(seed=0)
    assert obs["map"].shape == (len(MAP_CHANNELS), 81, 81) and env.observation_space.contains(obs)


def test_recall_reward_sums_to_recall_gain():
    env = RecallReward(make("FloorPlan2"), rho=0.01, beta=0.0)
    _, info = env.reset(seed=0)
    start, total, t = info["node_recall"], 0.0, 0
    for _ in range(10):
        _, r, term, trunc, info = env.step(np.array([1, 2]))
        total, t = total + r, t + 1
    assert total == pytest.approx(info["node_recall"] - start - 0.01 * t)


def _ego_cells(env: ExplorerObservation) -> np.ndarray:
    """(2, S, S) world cells of the egocentric pixels of the wrapper's last observation."""
    (x, z), heading = env._prev  # the pose the last observation was made at
    offx, offz = env._ego[heading]
    return np.stack([x + offx, z + offz])


def test_the_range_sensor_sees_floor_up_to_the_first_obstacle_and_marks_the_frontier():
    from sb3_essgg.envs.explorer_obs import FREE_SPACE_CHANNELS

    env = ExplorerObservation(gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False),
                              radius=8, view_depth=6, free_space=True)
    free_ch, blocked_ch, frontier_ch = (len(MAP_CHANNELS) + i
                                        for i in range(len(FREE_SPACE_CHANNELS)))
    obs, _ = env.reset(seed=0)
    scene = env.unwrapped.scene
    assert obs["map"].shape[0] == len(MAP_CHANNELS) + 3 and env.observation_space.contains(obs)
    assert len(obs["scalars"]) == len(SCALARS) + 1 + 16
    seen = []
    for _ in range(4):  # a full turn on the spot
        m = obs["map"]
        cells = _ego_cells(env)
        floor = np.vectorize(lambda x, z: scene.position_index_of_cell((int(x), int(z))) >= 0)(
            *cells)
        free, blocked = m[free_ch] > 0, m[blocked_ch] > 0
        assert free[8, 8] and not (free & blocked).any()
        assert floor[free].all() and not floor[blocked].any()  # the sensor is the geometry
        assert (m[frontier_ch] <= m[free_ch]).all()  # the frontier lies on seen floor
        assert obs["scalars"][len(SCALARS)] == pytest.approx(min(env._frontier().sum() / 20, 1))
        seen.append(int((free | blocked).sum()))
        obs, *_ = env.step(np.array([0, 1]))  # rotate on the spot
    assert seen == sorted(seen) and seen[-1] > seen[0]  # the memory grows with the turn
    plain = make()  # without free_space: the channels and scalars of before
    o, _ = plain.reset(seed=0)
    assert o["map"].shape[0] == len(MAP_CHANNELS) and len(o["scalars"]) == len(SCALARS) + 16


def test_a_wall_hides_the_floor_behind_it():
    """Line of sight: a cone cell behind a cell the agent cannot stand on is not seen."""
    env = ExplorerObservation(gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False),
                              radius=8, view_depth=6, free_space=True)
    env.reset(seed=0)
    env._mem[:] = 0.0
    env._floor[:] = True
    (x, z), heading = env._prev
    ix, iz = env._index(np.array((x, z)))
    from sb3_essgg.envs.motion import AHEAD

    ax, az = AHEAD[heading]
    env._floor[ix + 2 * ax, iz + 2 * az] = False  # an obstacle two cells ahead
    env._sense_floor(int(ix), int(iz), heading)
    assert env._mem[8, ix + 2 * ax, iz + 2 * az] == 1  # seen blocked
    assert env._mem[7, ix + ax, iz + az] == 1  # the cell before it seen free
    for k in (3, 4, 5, 6):  # straight behind it: neither
        assert env._mem[7, ix + k * ax, iz + k * az] == 0
        assert env._mem[8, ix + k * ax, iz + k * az] == 0
