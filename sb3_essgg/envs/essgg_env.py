"""``ESSGG-v0``: explore a real AI2-THOR kitchen and build its semantic scene graph."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState, RewardConfig, finite
from sb3_essgg.envs.motion import (
    MOVES,
    N_ACTIONS,
    ROTATIONS,
    START_ACTION,
    checked_pose_index,
    encode_action,
    next_pose,
)
from sb3_essgg.envs.observation import POSITION_LIMIT, GraphLayout, GSSGArrays, LSSGCache
from sb3_essgg.envs.scene_schedule import SceneSchedule
from sb3_essgg.scenes.catalog import resolve_scenes
from sb3_essgg.scenes.drawing.render import CameraConfig, render_view
from sb3_essgg.scenes.drawing.render_cache import RenderCache, shared_render_cache
from sb3_essgg.scenes.scene import N_HEADINGS, Scene
from sb3_essgg.scenes.visibility import check_visibility, scene_with_visibility

__all__ = ["N_ACTIONS", "START_ACTION", "ESSGGEnv", "encode_action", "shared_render_cache"]


class ESSGGEnv(gym.Env):
    """Embodied Semantic Scene Graph Generation on pre-recorded AI2-THOR kitchens.

    ## Description

    The agent stands on a 0.25 m grid of a kitchen facing one of four headings (AI2-THOR yaw:
    0° looks along +z, 90° along +x). Each step it moves, then rotates; it sees the objects
    AI2-THOR recorded as visible from its new pose, with soft visibility ``v`` (thesis eq.
    13–14, parameters as ``visibility`` names), and folds that local scene graph (LSSG) into
    its global scene graph (GSSG) by eq. 15
    (:mod:`sb3_essgg.envs.graph_state`). The task: a complete GSSG in few steps.

    ## Action Space

    ``MultiDiscrete([5, 3])``: ``(move, rotate)``.

    * move 0 … 4: Pass, MoveAhead, MoveBack, MoveLeft, MoveRight (0.25 m relative to the
      heading; left / right strafe);
    * rotate 0 … 2: Pass, RotateLeft, RotateRight (±90°).

    The move is applied first. ``(0, 0)`` is **Stop**. A move onto a cell that is not reachable
    leaves the agent in place (``info["move_success"] = False``); rotations always succeed.
    Anything but two integers in range raises ``ValueError``.

    ## Observation Space

    ``Dict`` (``N`` = ``max_nodes``, ``E`` = ``max_edges``, ``H×W`` = ``image_size``):

    * ``rgb`` — Box uint8 (3, H, W) ∈ [0, 255]: schematic egocentric render of the objects'
      boxes (``camera_height`` m above the floor, ``fov_deg``, horizon 0); only with
      ``observe_rgb``.
    * ``depth`` — Box float32 (1, H, W) ∈ [0, 20] m along the optical axis; only with
      ``observe_depth``.
    * ``lssg_*`` / ``gssg_*`` — the padded LSSG of the current view and the GSSG, six Boxes each
      (:mod:`sb3_essgg.envs.observation`): ``node_types`` int64 (N,), ``node_features``
      float32 (N, 4) = x, y, z (m) and visibility ∈ [0, 1] (v in the LSSG, V in the GSSG),
      ``node_mask`` int8 (N,), ``edge_index`` int64 (2, E), ``edge_types`` int64 (E,),
      ``edge_mask`` int8 (E,).
    * ``last_action`` — Discrete(16): ``move * 3 + rotate`` of the previous step; 15 at reset.
    * ``pose`` — Box float32 (4,): x, z (m), sin and cos of the heading.

    Every returned observation is a fresh snapshot: later steps never modify it.

    ## Rewards

    ``r_t = S_t − S_{t−1}`` with ``S_t = λ_node(R_node + λ_p P_node) + R_edge + λ_p·1 +
    λ_d·diversity_t − ρ·t`` (eq. 17–19): R_node / R_edge the fractions of the scene's GT objects
    seen (V ≥ ``seen_threshold``) and GT relations found, P_node the mean V over GSSG nodes,
    diversity the number of distinct (object, pose) pairs observed, ρ = ``step_penalty``.
    Every step, Stop included, observes the pose it ends in.

    ## Starting State

    The scene is drawn by ``scene_sampling`` and the pose uniformly among the scene's reachable
    poses, reproducibly from the seed; ``reset(options={"scene": name, "pose": (x, z,
    heading_deg)})`` fixes either. The view at the start pose is integrated into ``S_0``
    (not rewarded, unless ``credit_start_view``).

    ## Episode End

    * **Termination**: the agent chooses Stop ``(0, 0)``.
    * **Truncation**: ``max_steps`` steps were taken without Stop (thesis 40).

    ## Info

    Each step: ``node_recall``, ``edge_recall``, ``steps``, ``move_success``, ``path_length``
    (m so far), ``move_success_rate`` (so far), ``scene``, ``pose`` (x, z, heading°); at the
    episode's end also ``episode_metrics`` (:meth:`episode_metrics`). The flat keys are what a
    Monitor's ``info_keywords`` can record.

    ## Arguments

    :param scenes: the kitchens: a split name (``"train"`` FloorPlan1–5, 7, 9–12; ``"test"``
        FloorPlan13–15; ``"all"``), a scene name, a ``.scene.npz`` path, or a list of these.
        Default ``"train"`` (thesis 7.2).
    :param visibility: the eq. 13–14 parameters of every kitchen's v
        (:mod:`sb3_essgg.scenes.visibility`): ``"thesis"`` (default; σ 1.0, c_base 3.5 m,
        k_size 1.5, s_ref 0.5 m in every kitchen, as the thesis's env computes it),
        ``"recorded"`` (the shipped values: FloorPlan1–12 at σ 1.5, c_base 2.9 — every figure
        measured before this default), or a mapping with ``sigma`` and ``c_base`` (and
        optionally ``k_size``, ``s_ref``).
    :param max_steps: step cap, after which the episode is truncated (thesis 40).
    :param step_penalty: ρ of eq. 19, subtracted per step (thesis Table 2: 0.014 for A2C-LSTM).
    :param visibility_update: when eq. 15 credits a known object again: ``"every_step"``
        (thesis; repeated views count, the spin loophole of 7.5), ``"once_per_pose"``, or
        ``"once_per_position"`` (strict: once per object and grid position).
    :param scene_sampling: ``"random"`` (a scene drawn uniformly per episode), ``"cycle"``
        (each scene once per round, shuffled per round) or ``"fixed"`` (each scene once per
        round in the order of ``scenes``: the thesis's macro-episodes;
        :mod:`sb3_essgg.envs.scene_schedule`).
    :param credit_start_view: take S_0 with R_node = R_edge = 0, so that the first step's
        reward also credits the recall of the start view (the thesis's env); default False
        (S_0 includes it, unrewarded).
    :param image_size: render size in pixels, an int (square) or (H, W) (thesis 224).
    :param observe_rgb: include the ``rgb`` render (needed by the extractor's
        ``vision="finetune"``/``"frozen"``). Default False, as in every shipped config (graph-only
        or cached vision), so ``gym.make("ESSGG-v0")`` has their observation layout.
    :param observe_depth: include the ``depth`` image.
    :param fov_deg: horizontal field of view of the render in degrees (AI2-THOR's 90).
    :param camera_height: camera height above the floor in metres (1.5).
    :param max_nodes: node capacity N of the padded graphs (96 fits every shipped kitchen).
    :param max_edges: edge capacity E of the padded graphs (192 fits every shipped kitchen).
    :param alpha: α of eq. 15, the weight of a repeated observation (0.9), in [0, 1].
    :param seen_threshold: V at which an object counts as seen (0.8, thesis 6.3.2), in (0, 1].
    :param lambda_node: λ_node of eq. 18, the weight of the node terms (0.1).
    :param lambda_p: λ_p of eq. 18, the weight of the precision terms (0.5).
    :param lambda_d: λ_d of eq. 19, the weight of the diversity count (0.001).
    :param render_mode: ``None`` or ``"rgb_array"`` (:meth:`render` returns the (H, W, 3) view).
    :param render_cache: where renders are cached; default the process-wide
        :func:`shared_render_cache`.
    :param lssg_cache_poses: how many encoded LSSGs this env keeps (least recently used are
        dropped; ≈ 7 KB each).

    ## Version History

    * v0: the thesis env on the 13 recorded kitchens; ``observe_rgb`` now defaults to False;
      ``visibility="thesis"`` is the default (before it, the train kitchens served their
      recorded σ 1.5 / c_base 2.9 values: ``visibility="recorded"``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, scenes: str | Sequence[str] = "train", max_steps: int = 40,
                 step_penalty: float = 0.014, visibility_update: str = "every_step",
                 scene_sampling: str = "random", image_size: int | tuple[int, int] = 224,
                 observe_rgb: bool = False, observe_depth: bool = False,
                 fov_deg: float = 90.0, camera_height: float = 1.5,
                 max_nodes: int = 96, max_edges: int = 192, alpha: float = 0.9,
                 seen_threshold: float = 0.8, lambda_node: float = 0.1, lambda_p: float = 0.5,
                 lambda_d: float = 0.001, render_mode: str | None = None,
                 render_cache: RenderCache | None = None, lssg_cache_poses: int = 2048,
                 visibility: str | dict[str, float] = "thesis",
                 credit_start_view: bool = False) -> None:
        # Checks every weight (finite, α and the threshold in range), naming the argument.
        self.reward_config = RewardConfig(lambda_node, lambda_p, lambda_d, step_penalty, alpha,
                                          seen_threshold)
        if visibility_update not in VISIBILITY_MODES:
            raise ValueError(
                f"visibility_update={visibility_update!r}: expected one of {VISIBILITY_MODES}"
            )
        if int(max_steps) < 1:
            raise ValueError(f"max_steps={max_steps!r}: expected a positive integer")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: expected None or 'rgb_array'")
        self.visibility = check_visibility(visibility)
        self.scenes: list[Scene] = [scene_with_visibility(s, self.visibility)
                                    for s in resolve_scenes(scenes)]
        self._by_name = {s.name: s for s in self.scenes}
        self.layout = GraphLayout(max_nodes, max_edges)
        for s in self.scenes:
            self.layout.check(s)
        self.max_steps = int(max_steps)
        self.visibility_update = visibility_update
        self.scene_sampling = scene_sampling
        self.credit_start_view = bool(credit_start_view)
        h, w = (image_size, image_size) if isinstance(image_size, int) else image_size
        self.camera = CameraConfig(width=int(w), height=int(h),
                                   fov_deg=finite("fov_deg", fov_deg),
                                   camera_height=finite("camera_height", camera_height))
        self.observe_rgb, self.observe_depth = bool(observe_rgb), bool(observe_depth)
        self.render_mode = render_mode
        self.action_space = spaces.MultiDiscrete([len(MOVES), len(ROTATIONS)])
        obs_spaces: dict[str, spaces.Space] = {}
        if self.observe_rgb:
            obs_spaces["rgb"] = spaces.Box(0, 255, (3, int(h), int(w)), np.uint8)
        if self.observe_depth:
            obs_spaces["depth"] = spaces.Box(0.0, self.camera.max_depth, (1, int(h), int(w)),
                                             np.float32)
        obs_spaces.update(self.layout.spaces("lssg"))
        obs_spaces.update(self.layout.spaces("gssg"))
        obs_spaces["last_action"] = spaces.Discrete(N_ACTIONS + 1)
        obs_spaces["pose"] = spaces.Box(
            np.array([-POSITION_LIMIT, -POSITION_LIMIT, -1, -1], np.float32),
            np.array([POSITION_LIMIT, POSITION_LIMIT, 1, 1], np.float32), dtype=np.float32,
        )
        self.observation_space = spaces.Dict(obs_spaces)
        self._lssg = LSSGCache(lssg_cache_poses)
        self._render_cache = render_cache if render_cache is not None else shared_render_cache()
        self._schedule = SceneSchedule(self.scenes, scene_sampling)
        self.scene: Scene = self.scenes[0]
        self.state: GraphState | None = None

    # -- Gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode. ``options``: ``{"scene": name, "pose": (x, z, heading_deg)}``,
        each optional; otherwise the scene is drawn by ``scene_sampling`` and the pose uniformly
        from the scene's reachable poses, reproducibly from ``seed``."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"scene", "pose"}
        if unknown:
            raise ValueError(f"reset options {sorted(unknown)} unknown: expected 'scene', 'pose'")
        if "scene" in options:
            name = str(options["scene"])
            if name not in self._by_name:
                raise ValueError(f"scene {name!r} is not in this env's scenes "
                                 f"{sorted(self._by_name)}")
            self.scene = self._by_name[name]
        else:
            self.scene = self._schedule.draw(self.np_random)
        if options.get("pose") is not None:
            pose_index = checked_pose_index(self.scene, options["pose"])
        else:
            pose_index = int(self.np_random.integers(self.scene.n_poses))
        self._pose_index = pose_index
        p, self._heading = divmod(pose_index, N_HEADINGS)
        self._cell = self.scene.cell(*self.scene.grid_xz[p])
        self.state = GraphState(self.scene, self.reward_config, self.visibility_update)
        self.state.integrate(pose_index)
        self._gssg = GSSGArrays(self.layout, self.scene)
        self._score = self.state.score()
        if self.credit_start_view:  # thesis: S_0 without the start view's recall terms
            self._score -= (self.reward_config.lambda_node * self.state.node_recall
                            + self.state.edge_recall)
        self._last_action = START_ACTION
        self._done = False
        self._moves_tried = self._moves_ok = 0
        self._return = 0.0
        self.trajectory: list[tuple[float, float, int]] = [self.scene.pose(pose_index)]
        self.recalls: list[float] = [self.state.node_recall]  # after 0, 1, … steps
        return self._observation(), self._info(move_success=True)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self.state is None or self._done:
            raise RuntimeError("ESSGGEnv.step() called before reset() or after the episode ended")
        move, rotate = self._check_action(action)
        self._moves_tried += move != 0
        self._cell, self._heading, ok = next_pose(self.scene, self._cell, self._heading, move,
                                                  rotate)
        self._moves_ok += move != 0 and ok
        p = self.scene.position_index_of_cell(self._cell)
        self._pose_index = p * N_HEADINGS + self._heading
        self.state.advance(self._pose_index)
        score = self.state.score()
        reward = score - self._score
        self._score = score
        self._return += reward
        self._last_action = encode_action(move, rotate)
        self.trajectory.append(self.scene.pose(self._pose_index))
        self.recalls.append(self.state.node_recall)
        terminated = move == 0 and rotate == 0
        truncated = not terminated and self.state.t >= self.max_steps
        self._done = terminated or truncated
        info = self._info(move_success=ok)
        if self._done:
            info["episode_metrics"] = self.episode_metrics()
        return self._observation(), float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """Egocentric (H, W, 3) uint8 image of the current pose (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array" or self.state is None:
            return None
        return np.ascontiguousarray(self._views()[0].transpose(1, 2, 0))

    @property
    def pose_index(self) -> int:
        """Pose index (``p * 4 + k``, see :class:`~sb3_essgg.scenes.Scene`) of the agent now."""
        return self._pose_index

    # -- metrics ------------------------------------------------------------------------------
    def episode_metrics(self) -> dict[str, float]:
        """Per-episode figures: ``node_recall`` (eq. 20), ``steps``, ``edge_recall``,
        ``path_length`` (m), ``move_success_rate`` (successful / attempted moves, 1.0 when no
        move was attempted), ``return`` (Σ r_t). Steps-for-Score-1 (eq. 22) is defined on the
        means over episodes: :func:`sb3_essgg.metrics.aggregate` computes it."""
        st = self.state
        return {
            "node_recall": st.node_recall,
            "steps": float(st.t),
            "edge_recall": st.edge_recall,
            **self._motion_stats(),
            "return": self._return,
        }

    def top_down(self, path: str | os.PathLike | None = None, title: str | None = None
                 ) -> np.ndarray:
        """Floor plan with objects (seen in green), this episode's path, a legend, a 1 m scale
        bar and the Node Recall after each step; PNG if ``path``."""
        from sb3_essgg.scenes.drawing.top_down import top_down

        scene, st = self.scene, self.state
        title = title or f"{scene.name}  {st.t} steps  Node Recall {st.node_recall:.2f}"
        return top_down(scene.aabb_min, scene.aabb_max, scene.object_types, scene.grid_xz,
                        self.trajectory, seen=st.seen_mask(), path=path, title=title,
                        recalls=self.recalls)

    # -- internals ----------------------------------------------------------------------------
    def _check_action(self, action: Any) -> tuple[int, int]:
        a = np.asarray(action)
        if a.shape != (2,) or a.dtype.kind not in "iu":
            raise ValueError(
                f"action {action!r}: expected 2 integers (move ∈ [0, 4], rotate ∈ [0, 2]) as in "
                f"MultiDiscrete([5, 3]); got shape {a.shape}, dtype {a.dtype}"
            )
        move, rotate = int(a[0]), int(a[1])
        if not (0 <= move < len(MOVES) and 0 <= rotate < len(ROTATIONS)):
            raise ValueError(
                f"action {action!r}: move must be in [0, 4] {MOVES} and rotate in [0, 2] "
                f"{ROTATIONS}"
            )
        return move, rotate

    def _views(self) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (3, H, W) uint8, depth (1, H, W) float32) of the current pose, cached. Depth is
        kept only when observed (else a (0,) placeholder) so the cache holds twice the poses."""
        scene, pose, keep_depth = self.scene, self._pose_index, self.observe_depth

        def draw() -> tuple[np.ndarray, np.ndarray]:
            x, z, heading = scene.pose(pose)
            rgb, depth = render_view(scene.aabb_min, scene.aabb_max, scene.object_types, x, z,
                                     heading, self.camera)
            rgb = np.ascontiguousarray(rgb.transpose(2, 0, 1))
            return rgb, (depth[None] if keep_depth else np.zeros(0, np.float32))

        key = (scene.fingerprint, pose, self.camera, keep_depth)  # content, not path: no stale
        return self._render_cache.get_or_render(key, draw)

    def _lssg_arrays(self) -> dict[str, np.ndarray]:
        scene, pose = self.scene, self._pose_index

        def encode() -> dict[str, np.ndarray]:
            objs, vals = scene.visible(pose)
            slot_of = np.zeros(scene.n_objects, dtype=np.int64)
            slot_of[objs] = np.arange(len(objs))
            return self.layout.encode("lssg", scene, objs, vals, scene.pose_edges(pose), slot_of)

        return self._lssg.get((scene.name, pose), encode)

    def _observation(self) -> dict[str, np.ndarray]:
        st = self.state
        obs: dict[str, np.ndarray] = {}
        if self.observe_rgb or self.observe_depth:
            rgb, depth = self._views()  # read-only cache entries: hand out copies
            if self.observe_rgb:
                obs["rgb"] = rgb.copy()
            if self.observe_depth:
                obs["depth"] = depth.copy()
        for k, v in self._lssg_arrays().items():
            obs[k] = v.copy()
        self._gssg.update(st.node_order, st.edge_order, st.V, st.slot)
        obs.update(self._gssg.arrays("gssg"))
        obs["last_action"] = np.int64(self._last_action)
        x, z = self.scene.grid_xz[self._pose_index // N_HEADINGS]
        rad = np.deg2rad(self._heading * 90.0)
        obs["pose"] = np.array([x, z, np.sin(rad), np.cos(rad)], dtype=np.float32)
        return obs

    def _motion_stats(self) -> dict[str, float]:
        """``path_length`` (m moved) and ``move_success_rate`` (successful / attempted moves,
        1.0 when no move was attempted) of the episode so far."""
        return {"path_length": self._moves_ok * self.scene.grid_size,
                "move_success_rate": (self._moves_ok / self._moves_tried if self._moves_tried
                                      else 1.0)}

    def _info(self, move_success: bool) -> dict[str, Any]:
        return {
            "node_recall": self.state.node_recall,
            "edge_recall": self.state.edge_recall,
            "steps": self.state.t,
            "move_success": bool(move_success),
            **self._motion_stats(),
            "scene": self.scene.name,
            "pose": self.scene.pose(self._pose_index),
        }
