"""Training speed of registry agents side by side, through ``train.py`` itself; prints JSON.

    python bench/registry_throughput.py [--agents graph_explorer_ego explorer_thesis]
        [--steps 4096] [--repeats 2] [--threads 1] [--out FILE]

Each repeat trains every agent once, in turn (interleaved, so load drifts hit all agents
alike), each in its own ``train.py`` process: ``--algo`` and ``--conf-file`` from the agent
registry, ``-n STEPS``, seed 0, ``--num-threads THREADS``. The speed is SB3's own ``time/fps``
of the last log line (env steps ÷ wall time inside ``learn``: rollouts and updates, not the
process start or the env and model construction). Per agent: every repeat's fps, the median,
and the median's ratio to the first agent's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FPS = re.compile(r"\|\s+fps\s+\|\s+(\d+)")


def train_fps(agent: str, steps: int, threads: int) -> float:
    """SB3's ``time/fps`` at the end of training ``agent`` for ``steps`` env steps."""
    from sb3_essgg.zoo.registry import agent_spec

    algo = agent_spec(agent).algo
    with tempfile.TemporaryDirectory() as logs:
        cmd = [sys.executable, str(ROOT / "train.py"), "--algo", algo, "--env", "ESSGG-v0",
               "--conf-file", str(ROOT / "hyperparams" / f"{agent}.py"), "-n", str(steps),
               "-f", logs, "--seed", "0", "--num-threads", str(threads), "--log-interval", "1"]
        env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=logs, env=env)
    if done.returncode != 0:
        raise RuntimeError(f"{agent}: train.py failed:\n{done.stderr[-2000:]}")
    found = FPS.findall(done.stdout)
    if not found:
        raise RuntimeError(f"{agent}: no fps line in train.py's output (steps={steps} may be "
                           "shorter than one rollout)")
    return float(found[-1])


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--agents", nargs="+", default=["graph_explorer_ego", "explorer_thesis"])
    p.add_argument("--steps", type=int, default=4096)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    fps: dict[str, list[float]] = {a: [] for a in args.agents}
    load = []
    for _ in range(args.repeats):
        for agent in args.agents:
            load.append(os.getloadavg()[0])
            fps[agent].append(train_fps(agent, args.steps, args.threads))
    first = float(np.median(fps[args.agents[0]]))
    result = {
        "machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
        "threads": args.threads, "steps": args.steps, "repeats": args.repeats,
        "load_1min": [round(x, 2) for x in load], "time": time.strftime("%Y-%m-%d %H:%M"),
        "agents": {a: {"fps": v, "median_fps": float(np.median(v)),
                       "ratio_to_first": float(np.median(v)) / first} for a, v in fps.items()},
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        from sb3_essgg.io import atomic_write_text

        atomic_write_text(args.out, text + "\n")
    return result


if __name__ == "__main__":
    main()
