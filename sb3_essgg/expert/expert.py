"""The oracle expert: viewpoint cover → MMAS visiting order → 2-step lookahead on the env's actions.

Thesis 6.4.1, stage 3, with the thesis's bug fixed: its lookahead scored the visibility gain on
the *unsimulated* env, so every candidate got the same gain term and only the heuristic terms
decided. Here each candidate sequence is simulated on a :meth:`GraphState.copy` with the exact
env rules (:func:`~sb3_essgg.envs.motion.next_pose`, :meth:`GraphState.integrate`) and
scored on the simulated states.

The expert is an oracle: it reads the true scene and GSSG of the env it acts in
(``env.unwrapped.scene``, ``.state``, ``.trajectory[-1]`` for the pose), so it needs the env
at construction; its ``predict`` has the SB3 signature of :mod:`sb3_essgg.agents` and ignores the
observation content.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from sb3_essgg.envs.graph_state import GraphState
from sb3_essgg.envs.motion import next_pose
from sb3_essgg.expert.aco import aco_path
from sb3_essgg.expert.cover import MIN_GAIN, greedy_cover
from sb3_essgg.expert.navigation import (
    NON_STOP_ACTIONS,
    UNREACHABLE,
    GridGraph,
    grid_graph,
    rotation_distance,
)
from sb3_essgg.scenes.scene import N_HEADINGS

STOP = np.array([0, 0], dtype=np.int64)


@dataclass(frozen=True)
class LookaheadWeights:
    """Weights of the per-step heuristic (thesis eq. 16, H = S_vis + S_exp + S_rot, plus the
    progress term that replaces the thesis's fixed "movement towards the target" choice).

    Attributes:
        gain: per unit of capped visibility gain Σ(min(V', 0.8) − min(V, 0.8)) (S_vis).
        seen: bonus per object whose V crosses 0.8 (S_vis).
        new_view: bonus for entering a pose not visited this episode (S_exp).
        progress: per step of pose distance gained towards the target viewpoint.
        heading: penalty per 90° between heading and the target's heading (S_rot), applied
            only within ``close`` moves of the target position.
        close: grid distance (moves) at which the heading term applies.
        discount: weight of the second step of the lookahead.
        finish: bonus for the step that gets the last object seen. A finished branch has no
            second step, so without it a branch finishing one step later (collecting progress
            on both steps) would outscore finishing now; finishing first wins once
            ``(1 − discount)·finish`` exceeds that progress (≈ 2 × 0.6 here), hence large.
    """

    gain: float = 1.0
    seen: float = 1.0
    new_view: float = 0.02
    progress: float = 0.6
    heading: float = 0.3
    close: int = 1
    discount: float = 0.9
    finish: float = 10.0


class ExpertAgent:
    """Oracle expert with SB3's ``predict`` interface, for one (non-vector) ``ESSGG-v0`` env.

    Plan (on a new episode, and again whenever the rest of the plan no longer completes the
    cover): greedy viewpoint cover of the objects not yet seen from the current GSSG, then an
    MMAS open path from the agent's pose through the viewpoints. Each step: drop viewpoints that
    were reached or can no longer add visibility (and, with ``replan_on_progress``, re-plan from
    the new state then: the lookahead often sees objects on the way, so the old cover is
    stale), then choose the non-Stop action with the best 2-step simulated score. Stop once
    every object is seen, or when no reachable pose can add anything. If the lookahead dawdles
    (more steps on one viewpoint than its distance plus ``patience``), it switches to pure
    shortest-path progress until that viewpoint is reached, so the expert cannot loop.

    Args:
        env: the env it acts in (wrappers allowed; ``env.unwrapped`` is read).
        seed: seeds the MMAS RNG and the random tie-breaking of ``deterministic=False``.
        weights: lookahead heuristic weights.
        aco_kwargs: extra arguments of :func:`~sb3_essgg.expert.aco.aco_path`.
        patience: extra steps allowed per viewpoint before strict shortest-path mode.
        replan_on_progress: re-plan whenever a viewpoint is dropped (default; 20 % fewer
            steps to full coverage than keeping the first plan, measured on all 13 scenes).

    Attributes (diagnostics of the current episode): ``plan`` (remaining target poses),
    ``n_plans`` (plans made), ``last_scores`` (dict first action → score of the last decision).
    """

    name = "expert"

    def __init__(self, env: gym.Env, seed: int | Sequence[int] | None = 0,
                 weights: LookaheadWeights = LookaheadWeights(),
                 aco_kwargs: dict[str, Any] | None = None, patience: int = 6,
                 replan_on_progress: bool = True) -> None:
        self.env = env
        self.weights = weights
        self.aco_kwargs = dict(aco_kwargs or {})
        self.patience = int(patience)
        self.replan_on_progress = bool(replan_on_progress)
        self.rng = np.random.default_rng(seed)
        self._episode: GraphState | None = None
        self.plan: list[int] = []
        self.n_plans = 0
        self.last_scores: dict[tuple[int, int], float] = {}

    # -- env access ---------------------------------------------------------------------------
    @property
    def _base(self) -> Any:
        return self.env.unwrapped

    def current_pose(self) -> int:
        """Pose index the env's agent stands on."""
        base = self._base
        x, z, heading = base.trajectory[-1]
        return base.scene.pose_index(x, z, heading)

    # -- SB3 interface ------------------------------------------------------------------------
    def predict(self, observation: dict[str, np.ndarray] | None = None,
                state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = False) -> tuple[np.ndarray, None]:
        """The expert's action ((2,) int64 ``(move, rotate)``) for the env's current state.

        ``observation`` is only checked to be unbatched: the expert reads the env itself.
        """
        if observation is not None and np.asarray(observation["pose"]).ndim != 1:
            raise ValueError("ExpertAgent drives one env (it reads its true state); got a "
                             "batched observation")
        gs = self._base.state
        if gs is None:
            raise RuntimeError("ExpertAgent.predict() before env.reset()")
        start = episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0])
        if start or gs is not self._episode:
            self._new_episode(gs)
        return self._act(gs, deterministic), None

    # -- planning -----------------------------------------------------------------------------
    def _new_episode(self, gs: GraphState) -> None:
        self._episode = gs
        self.graph: GridGraph = grid_graph(gs.scene)
        self.plan = []
        self.n_plans = 0
        self._target: int | None = None
        self._budget = 0
        self._replan(gs, self.current_pose())

    def _replan(self, gs: GraphState, pose: int) -> None:
        """Cover of the unseen objects from the reachable poses, MMAS order from ``pose``."""
        self.n_plans += 1
        reach = self.graph.distances[pose // N_HEADINGS] < UNREACHABLE
        allowed = np.repeat(reach, N_HEADINGS)
        allowed[pose] = False  # the agent cannot stay on its pose: Pass+Pass is Stop
        cover = greedy_cover(gs, allowed)
        # What this plan can achieve: all objects, or fewer if some cannot be seen from here.
        self._goal = cover.state.V >= gs.config.seen_threshold
        if len(cover) == 0:
            self.plan = []
            return
        nodes = np.concatenate([[pose], cover.poses])
        dist = self.graph.pose_distances(nodes, nodes).astype(np.float64)
        order, _ = aco_path(dist, 0, seed=self.rng, **self.aco_kwargs)
        self.plan = [int(p) for p in nodes[order[1:]]]

    def _plan_completes(self, gs: GraphState) -> bool:
        """Would visiting the rest of the plan still get every object of the plan's goal (all
        objects the cover could reach) to V ≥ 0.8? Eq. 15 depends on the order of views (a
        first sighting counts v, a later one α·v), so detours can spoil a plan."""
        sim = gs.copy()
        for p in self.plan:
            sim.integrate(p)
        return bool(np.all(sim.V[self._goal] >= gs.config.seen_threshold))

    def _update_plan(self, gs: GraphState, pose: int) -> None:
        # Reached viewpoints, and those that can add nothing any more, are done.
        before = len(self.plan)
        self.plan = [p for p in self.plan if p != pose and _gain(gs, p) >= MIN_GAIN]
        if (not self.plan or not self._plan_completes(gs)
                or (self.replan_on_progress and len(self.plan) < before)):
            self._replan(gs, pose)

    # -- acting -------------------------------------------------------------------------------
    def _act(self, gs: GraphState, deterministic: bool) -> np.ndarray:
        if gs.n_seen == gs.scene.n_objects:
            return STOP.copy()
        pose = self.current_pose()
        self._update_plan(gs, pose)
        if not self.plan:  # nothing reachable can add anything
            return STOP.copy()
        target = self.plan[0]
        if target != self._target:
            self._target = target
            self._budget = self._distance(pose, target) + self.patience
        strict = self._budget <= 0
        self._budget -= 1
        scores = self.score_actions(gs, pose, strict=strict)
        self.last_scores = scores
        best = max(scores.values())
        ties = [a for a, s in scores.items() if s >= best - 1e-12]
        pick = ties[0] if deterministic or len(ties) == 1 else ties[self.rng.integers(len(ties))]
        return np.array(pick, dtype=np.int64)

    def _distance(self, pose: int, target: int) -> int:
        g = self.graph.distances[pose // N_HEADINGS, target // N_HEADINGS]
        return int(max(g, rotation_distance(pose % N_HEADINGS, target % N_HEADINGS)))

    def _step(self, pose: int, action: tuple[int, int]) -> int:
        scene = self._base.scene
        p, k = divmod(pose, N_HEADINGS)
        cell = (int(self.graph.cells[p, 0]), int(self.graph.cells[p, 1]))
        cell, k, _ = next_pose(scene, cell, k, *action)
        return scene.position_index_of_cell(cell) * N_HEADINGS + k

    def _step_score(self, before: GraphState, after: GraphState, pose: int, new_pose: int,
                    target: int, strict: bool) -> float:
        """Heuristic value of one simulated step ``pose → new_pose`` (``after`` = ``before``
        with ``new_pose`` integrated)."""
        w = self.weights
        value = w.progress * (self._distance(pose, target) - self._distance(new_pose, target))
        grid = self.graph.distances[new_pose // N_HEADINGS, target // N_HEADINGS]
        if grid <= w.close:
            value -= w.heading * rotation_distance(new_pose % N_HEADINGS, target % N_HEADINGS)
        if strict:
            return value
        thr = before.config.seen_threshold
        gain = float(np.sum(np.minimum(after.V, thr) - np.minimum(before.V, thr)))
        value += w.gain * gain + w.seen * (after.n_seen - before.n_seen)
        value += w.new_view * float(not before.visited_poses[new_pose])
        n = before.scene.n_objects
        if after.n_seen == n > before.n_seen:
            value += w.finish
        return value

    def score_actions(self, gs: GraphState, pose: int, strict: bool = False
                      ) -> dict[tuple[int, int], float]:
        """2-step lookahead: score of each of the 14 non-Stop first actions = its step score +
        ``discount`` × the best step score of a second action, all on simulated states.

        The target of the second step is the next viewpoint if the first step reaches the
        current one. ``gs`` is not modified.
        """
        if not self.plan:
            raise RuntimeError("score_actions needs a plan: call predict() first")
        w = self.weights
        target = self.plan[0]
        after_target = self.plan[1] if len(self.plan) > 1 else target  # == target: plan ends
        level1: dict[int, float] = {}  # resulting pose → score (actions often coincide)
        out: dict[tuple[int, int], float] = {}
        for a1 in NON_STOP_ACTIONS:
            p1 = self._step(pose, a1)
            if p1 not in level1:
                s1 = gs.copy()
                s1.integrate(p1)
                v1 = self._step_score(gs, s1, pose, p1, target, strict)
                t2 = after_target if p1 == target else target
                seen2: dict[int, float] = {}
                # Reaching the last viewpoint, or seeing everything, ends the plan: no second
                # step is forced (the expert re-plans or Stops), so it is worth 0, not the
                # cost of walking off the viewpoint again.
                if s1.n_seen < gs.scene.n_objects and not (p1 == target and t2 == target):
                    for a2 in NON_STOP_ACTIONS:
                        p2 = self._step(p1, a2)
                        if p2 not in seen2:
                            s2 = s1.copy()
                            s2.integrate(p2)
                            seen2[p2] = self._step_score(s1, s2, p1, p2, t2, strict)
                level1[p1] = v1 + w.discount * max(seen2.values(), default=0.0)
            out[a1] = level1[p1]
        return out

    def __repr__(self) -> str:
        return f"ExpertAgent(weights={self.weights}, patience={self.patience})"


def _gain(gs: GraphState, pose: int) -> float:
    """Capped visibility gain of integrating one pose into ``gs`` (simulated on a copy)."""
    sim = gs.copy()
    sim.integrate(pose)
    thr = gs.config.seen_threshold
    return float(np.sum(np.minimum(sim.V, thr) - np.minimum(gs.V, thr)))
