"""ESSGG-v0 stepping speed on one core; prints JSON.

    python bench/env_throughput.py [--steps 20000] [--scenes train] [--image-size 224]

Measures steps/s of ``gym.make("ESSGG-v0")`` driven by a fixed random action sequence:

* ``graph_only`` — ``observe_rgb=False`` (LSSG/GSSG, pose, last action);
* ``render_cold`` — with the RGB render, render cache emptied first (every new pose renders);
* ``render_warm`` — the same steps again with the cache filled;
* ``dict_lookup_limit`` — a bare loop that looks up a precomputed observation per pose for the
  same pose sequence: what a pure lookup-table env could at best do.

``ratio_to_limit`` = steps/s ÷ the limit's. Target: ``render_warm`` ≥ 5,000 steps/s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import cv2
import gymnasium as gym
import numpy as np

import sb3_essgg
from sb3_essgg.envs import essgg_env


def _drive(env: gym.Env, actions: np.ndarray, seed: int) -> tuple[float, list]:
    poses = []
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, info = env.step(a)
        poses.append((info["scene"], info["pose"]))
        if term or trunc:
            env.reset()
    return time.perf_counter() - t0, poses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--scenes", default="train")
    parser.add_argument("--image-size", type=int, default=224)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    cv2.setNumThreads(1)

    rng = np.random.default_rng(args.seed)
    # Stop-free actions, so episodes run to the 40-step cap like a learning agent's early on.
    actions = np.stack([rng.integers(1, 5, args.steps), rng.integers(0, 3, args.steps)], 1)
    results: dict[str, dict] = {}

    env = gym.make("ESSGG-v0", scenes=args.scenes, observe_rgb=False)
    dt, poses = _drive(env, actions, args.seed)
    results["graph_only"] = {"steps_per_s": args.steps / dt}

    env = gym.make("ESSGG-v0", scenes=args.scenes, image_size=args.image_size,
                   observe_rgb=True)
    essgg_env.shared_render_cache().clear()
    dt, _ = _drive(env, actions, args.seed)
    results["render_cold"] = {"steps_per_s": args.steps / dt,
                              "renders": essgg_env.shared_render_cache().misses}
    dt, _ = _drive(env, actions, args.seed)
    results["render_warm"] = {"steps_per_s": args.steps / dt,
                              "cache_mb": essgg_env.shared_render_cache().nbytes / 2**20}

    # The limit: one dict lookup (and the copy an env must hand out) per step.
    obs, _ = env.reset(seed=args.seed)
    table = {key: {k: v.copy() for k, v in obs.items()} for key in set(poses)}
    t0 = time.perf_counter()
    for key in poses:
        out = {k: v.copy() for k, v in table[key].items()}
    dt = time.perf_counter() - t0
    del out
    results["dict_lookup_limit"] = {"steps_per_s": args.steps / dt}
    limit = results["dict_lookup_limit"]["steps_per_s"]
    for r in results.values():
        r["steps_per_s"] = round(r["steps_per_s"], 1)
        r["ratio_to_limit"] = round(r["steps_per_s"] / limit, 3)
    print(json.dumps({
        "bench": "env_throughput", "version": sb3_essgg.__version__, "steps": args.steps,
        "scenes": args.scenes, "image_size": args.image_size, "cores": 1,
        "cpu": platform.processor() or platform.machine(), "results": results,
        "target_render_warm_steps_per_s": 5000,
        "meets_target": results["render_warm"]["steps_per_s"] >= 5000,
    }, indent=2))


if __name__ == "__main__":
    main()
