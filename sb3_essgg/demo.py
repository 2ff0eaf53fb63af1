"""A short demo episode on a real kitchen: prints Node Recall, writes top-down and first-view PNGs.

Usage::

    python -m sb3_essgg.demo [--scene FloorPlan1] [--agent random|spin] [--seed 0] [--out logs/demo]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import gymnasium as gym

from sb3_essgg import ENV_ID  # importing sb3_essgg registers ESSGG-v0
from sb3_essgg.agents import AGENTS, make_agent
from sb3_essgg.envs.essgg_env import MOVES, ROTATIONS
from sb3_essgg.io import atomic_write_bytes
from sb3_essgg.metrics import steps_for_score_1
from sb3_essgg.scripts import run_command


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default="FloorPlan1")
    parser.add_argument("--agent", choices=sorted(AGENTS), default="random")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=40)
    parser.add_argument("--out", type=Path, default=Path("logs/demo"))
    args = parser.parse_args(argv)

    env = gym.make(ENV_ID, scenes=args.scene, max_steps=args.max_steps,
                   observe_rgb=True, render_mode="rgb_array")
    agent = make_agent(args.agent, seed=args.seed, stop_prob=0.0)
    obs, info = env.reset(seed=args.seed)
    print(f"{args.scene}: start at x={info['pose'][0]} z={info['pose'][1]} "
          f"heading={info['pose'][2]}°, Node Recall {info['node_recall']:.3f}")
    args.out.mkdir(parents=True, exist_ok=True)
    ok, png_bytes = cv2.imencode(".png", cv2.cvtColor(env.render(), cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("PNG encoding of the first view failed")
    atomic_write_bytes(args.out / "first_view.png", png_bytes.tobytes())
    state, done = None, False
    while not done:
        action, state = agent.predict(obs, state)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        print(f"step {info['steps']:2d}  {MOVES[action[0]]:>9}+{ROTATIONS[action[1]]:<11} "
              f"{'ok     ' if info['move_success'] else 'blocked'} reward {reward:+.4f}  "
              f"Node Recall {info['node_recall']:.3f}")
    m = info["episode_metrics"]
    png = args.out / f"top_down_{args.scene}.png"
    env.unwrapped.top_down(png)
    print(f"\nNode Recall {m['node_recall']:.3f} in {m['steps']:.0f} steps "
          f"(Steps-for-Score-1 {steps_for_score_1(m['steps'], m['node_recall']):.1f}, edge recall "
          f"{m['edge_recall']:.3f}, path {m['path_length']:.2f} m)")
    print(f"wrote {png} and {args.out / 'first_view.png'}")
    return m


if __name__ == "__main__":
    run_command(main)
