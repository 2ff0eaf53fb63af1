"""The oracle baseline: how many steps full coverage really takes, per scene.

Usage::

    python -m sb3_essgg.expert.report --scenes all --starts 20 [--out DIR] [--seed 0]
        [--visibility-update every_step] [--full-max-steps 200] [--max-steps 40]

Per scene, over ``--starts`` random start poses (the same poses for every column):

* ``cover`` — greedy viewpoint cover size from an empty GSSG;
* ``aco`` / ``exact`` — open-path length (steps) from the start pose through that cover, by MMAS
  with the thesis defaults and by the reference solver (Held–Karp, or 2-opt/Or-opt above
  :data:`~sb3_essgg.expert.aco.HELD_KARP_MAX` nodes), mean over starts, and the worst ratio;
* ``steps_full`` — expert steps until Node Recall first reaches 1.0, ``max_steps`` =
  ``--full-max-steps`` (the Stop step after it is not counted; an episode that never gets there
  counts as ``full_max_steps`` and is listed in ``not_full``);
* ``recall40`` — expert Node Recall after an episode with ``max_steps`` = ``--max-steps``, and
  the same for the uniform random walk.

Prints a markdown table; with ``--out`` writes ``expert_report.json`` and ``expert_report.md``
atomically (temporary file, then ``os.replace``).
"""

from __future__ import annotations

import argparse
import time
import zlib
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from sb3_essgg import ENV_ID  # importing sb3_essgg registers ESSGG-v0
from sb3_essgg.agents import RandomWalkAgent
from sb3_essgg.envs.graph_state import VISIBILITY_MODES, GraphState
from sb3_essgg.expert.aco import aco_path, reference_path
from sb3_essgg.expert.cover import greedy_cover
from sb3_essgg.expert.expert import ExpertAgent
from sb3_essgg.expert.navigation import grid_graph
from sb3_essgg.io import atomic_write_json, atomic_write_text
from sb3_essgg.scenes.catalog import resolve_scenes
from sb3_essgg.scenes.scene import Scene
from sb3_essgg.scripts import run_command


def _episode(env: gym.Env, agent: Any, scene: Scene, pose: int) -> list[float]:
    """Node Recall after 0 … T steps of one episode from a given pose."""
    obs, info = env.reset(options={"scene": scene.name, "pose": scene.pose(pose)})
    recalls, done = [info["node_recall"]], False
    while not done:
        action, _ = agent.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        recalls.append(info["node_recall"])
        done = terminated or truncated
    return recalls


def scene_report(scene: Scene, starts: int = 20, seed: int = 0,
                 visibility_update: str = "every_step", full_max_steps: int = 200,
                 max_steps: int = 40, aco_kwargs: dict[str, Any] | None = None
                 ) -> dict[str, Any]:
    """All report figures of one scene (see the module docstring)."""
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, zlib.crc32(scene.name.encode())])
    start_poses = rng.integers(scene.n_poses, size=starts)
    cover = greedy_cover(GraphState(scene, visibility_update=visibility_update))
    graph = grid_graph(scene)
    aco_len, ref_len, methods = [], [], set()
    for i, p in enumerate(start_poses):
        nodes = np.concatenate([[p], cover.poses])
        dist = graph.pose_distances(nodes, nodes).astype(np.float64)
        aco_len.append(aco_path(dist, 0, seed=[seed, i], **(aco_kwargs or {}))[1])
        _, length, method = reference_path(dist, 0)
        ref_len.append(length)
        methods.add(method)
    aco_a, ref_a = np.array(aco_len), np.array(ref_len)
    ratio = aco_a / np.maximum(ref_a, 1e-9)

    kwargs = {"scenes": [scene.name], "observe_rgb": False, "visibility_update": visibility_update}
    full_env = gym.make(ENV_ID, max_steps=full_max_steps, **kwargs)
    short_env = gym.make(ENV_ID, max_steps=max_steps, **kwargs)
    steps_full, not_full, recall_short = [], 0, []
    for i, p in enumerate(start_poses):
        recalls = _episode(full_env, ExpertAgent(full_env, seed=[seed, i]), scene, int(p))
        hit = next((t for t, r in enumerate(recalls) if r >= 1.0), None)
        not_full += hit is None
        steps_full.append(full_max_steps if hit is None else hit)
        recalls = _episode(short_env, ExpertAgent(short_env, seed=[seed, i]), scene, int(p))
        recall_short.append(recalls[-1])
    random_short = []
    walker = RandomWalkAgent(seed=seed)
    for p in start_poses:
        random_short.append(_episode(short_env, walker, scene, int(p))[-1])
    full_env.close()
    short_env.close()
    sf, rs, rw = np.array(steps_full, float), np.array(recall_short), np.array(random_short)
    return {
        "scene": scene.name, "objects": scene.n_objects, "positions": scene.n_positions,
        "starts": int(starts), "cover_size": len(cover), "cover_complete": cover.complete,
        "cover_poses": [list(scene.pose(int(p))) for p in cover.poses],
        "aco_length_mean": float(aco_a.mean()), "reference_length_mean": float(ref_a.mean()),
        "aco_over_reference_max": float(ratio.max()),
        "aco_over_reference_mean": float(ratio.mean()),
        "reference_method": "/".join(sorted(methods)),
        "steps_full_mean": float(sf.mean()), "steps_full_std": float(sf.std()),
        "steps_full_max": float(sf.max()), "not_full": int(not_full),
        "full_max_steps": int(full_max_steps),
        "recall_mean": float(rs.mean()), "recall_std": float(rs.std()),
        "random_recall_mean": float(rw.mean()), "random_recall_std": float(rw.std()),
        "max_steps": int(max_steps), "seconds": time.perf_counter() - t0,
    }


def markdown(rows: list[dict[str, Any]]) -> str:
    """The report as a markdown table (one row per scene, plus the mean)."""
    if not rows:
        return ""
    ms, fms = rows[0]["max_steps"], rows[0]["full_max_steps"]
    lines = [
        f"| scene | objects | cover | ACO path | exact path | ACO/exact max | steps to full "
        f"(max {fms}) | Node Recall @{ms} expert | Node Recall @{ms} random |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        miss = f" ({r['not_full']} not full)" if r["not_full"] else ""
        lines.append(
            f"| {r['scene']} | {r['objects']} | {r['cover_size']} | {r['aco_length_mean']:.1f} "
            f"| {r['reference_length_mean']:.1f} | {r['aco_over_reference_max']:.3f} | "
            f"{r['steps_full_mean']:.1f} ± {r['steps_full_std']:.1f}{miss} | "
            f"{r['recall_mean']:.3f} ± {r['recall_std']:.3f} | "
            f"{r['random_recall_mean']:.3f} ± {r['random_recall_std']:.3f} |")

    def mean(key: str) -> float:
        return float(np.mean([r[key] for r in rows]))

    lines.append(
        f"| **mean** | {mean('objects'):.1f} | {mean('cover_size'):.1f} | "
        f"{mean('aco_length_mean'):.1f} | {mean('reference_length_mean'):.1f} | "
        f"{max(r['aco_over_reference_max'] for r in rows):.3f} | {mean('steps_full_mean'):.1f} | "
        f"{mean('recall_mean'):.3f} | {mean('random_recall_mean'):.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description="Oracle expert report (cover, ACO, steps).")
    parser.add_argument("--scenes", nargs="+", default=["all"],
                        help="split name(s) (train/test/all), scene names or .scene.npz paths")
    parser.add_argument("--starts", type=int, default=20, help="random start poses per scene")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--visibility-update", choices=VISIBILITY_MODES, default="every_step")
    parser.add_argument("--full-max-steps", type=int, default=200)
    parser.add_argument("--max-steps", type=int, default=40)
    parser.add_argument("--aco-iterations", type=int,
                        help="override the MMAS iterations (default: the thesis's max(200, 20N))")
    parser.add_argument("--out", type=Path, help="folder for expert_report.json / .md")
    args = parser.parse_args(argv)
    if args.starts < 1:
        parser.error("--starts must be ≥ 1")
    scenes = resolve_scenes(args.scenes[0] if len(args.scenes) == 1 else args.scenes)
    aco_kwargs = {} if args.aco_iterations is None else {"n_iterations": args.aco_iterations}
    rows = []
    for scene in tqdm(scenes, desc="scenes"):
        rows.append(scene_report(scene, args.starts, args.seed, args.visibility_update,
                                 args.full_max_steps, args.max_steps, aco_kwargs))
    table = markdown(rows)
    print(table)
    result = {"settings": {k: (str(v) if isinstance(v, Path) else v)
                           for k, v in vars(args).items()}, "scenes": rows}
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(args.out / "expert_report.json", result)
        atomic_write_text(args.out / "expert_report.md", table + "\n")
        print(f"wrote {args.out / 'expert_report.json'} and expert_report.md")
    return result


if __name__ == "__main__":
    run_command(main)
