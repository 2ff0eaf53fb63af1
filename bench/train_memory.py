"""Memory of a thesis agent's training under glibc allocator settings; prints JSON.

    python bench/train_memory.py [--agent a2c_transformer] [--steps 6000] [--n-envs 10]
        [--settings none trim mmap1m mmap128k jemalloc] [--rounds 1] [--threads 1] [--out FILE]

Each setting trains a fresh model of ``--agent`` (the thesis config of ``bench/
train_throughput.py``'s ``build``, vision none) for ``--steps`` env steps in its own process,
one setting after another: ``none`` (glibc's defaults), ``trim`` (``malloc_trim(0)`` at the
end of every rollout), ``mmap1m`` / ``mmap128k`` (``MALLOC_MMAP_THRESHOLD_`` fixed at 1 MiB /
128 KiB, which also turns off glibc's rising threshold), ``jemalloc`` (jemalloc instead of
glibc's malloc, through ``LD_PRELOAD`` of the system's ``libjemalloc.so.2``, e.g. Debian's
``libjemalloc2``; reported as an error where it is not installed). Per setting: the RSS at the
end and its peak (MB, ``/proc/self/status``) and the training seconds (``--rounds`` > 1: a
list, one entry per round; jemalloc reads its options from ``MALLOC_CONF`` as usual). Whether
the memory is live tensors or the allocator's: ``--census`` also counts live tensors after 2k
and after ``--steps`` (equal counts: no tensor is kept).
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import gc
import json
import os
import platform
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = {"none": {}, "trim": {}, "mmap1m": {"MALLOC_MMAP_THRESHOLD_": "1048576"},
            "mmap128k": {"MALLOC_MMAP_THRESHOLD_": "131072"},
            "jemalloc": {"LD_PRELOAD": "libjemalloc.so.2"}}


def _status_mb(key: str) -> int:
    with open("/proc/self/status") as fh:
        line = next(row for row in fh if row.startswith(key + ":"))
    return int(line.split()[1]) // 1024


def _tensor_census() -> Counter:
    import torch

    gc.collect()
    return Counter((tuple(o.shape), str(o.dtype)) for o in gc.get_objects()
                   if isinstance(o, torch.Tensor))


def worker(args: argparse.Namespace) -> dict[str, Any]:
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    sys.path.insert(0, str(ROOT / "bench"))
    from train_throughput import build

    class TrimAfterRollout(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            ctypes.CDLL("libc.so.6").malloc_trim(0)

    torch.set_num_threads(args.threads)
    model = build(args.agent, "none", args.n_envs, "train")
    callback = TrimAfterRollout() if args.worker == "trim" else None
    out: dict[str, Any] = {}
    t0 = time.perf_counter()
    if args.census:
        model.learn(2000, callback=callback)
        first = _tensor_census()
        model.learn(args.steps - 2000, callback=callback, reset_num_timesteps=False)
        later = _tensor_census()
        out["tensors_changed"] = sum(abs(later[k] - first[k]) for k in set(first) | set(later))
    else:
        model.learn(args.steps, callback=callback)
    out.update(train_s=round(time.perf_counter() - t0), rss_mb=_status_mb("VmRSS"),
               peak_mb=_status_mb("VmHWM"))
    return out


def _run_setting(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """Train under setting ``name`` in a fresh process; its JSON, or ``{"error": [...]}``."""
    cmd = [sys.executable, __file__, "--worker", name, "--agent", args.agent,
           "--steps", str(args.steps), "--n-envs", str(args.n_envs),
           "--threads", str(args.threads)] + (["--census"] if args.census else [])
    # a preload the loader cannot find is ignored with a warning: glibc would be measured
    if "LD_PRELOAD" in SETTINGS[name] and ctypes.util.find_library("jemalloc") is None:
        return {"error": ["libjemalloc.so.2 not found (Debian: apt install libjemalloc2)"]}
    env = {**os.environ, "OMP_NUM_THREADS": str(args.threads), **SETTINGS[name]}
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--agent", default="a2c_transformer",
                   choices=("a2c_lstm", "a2c_transformer", "reinforce_lstm",
                            "reinforce_transformer"))
    p.add_argument("--steps", type=int, default=6000)
    p.add_argument("--n-envs", type=int, default=10)
    p.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--rounds", type=int, default=1,
                   help="repeat the settings, interleaved (each entry becomes a list)")
    p.add_argument("--census", action="store_true", help="count live tensors (slower)")
    p.add_argument("--out", type=Path)
    p.add_argument("--worker", choices=list(SETTINGS), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.census and args.steps <= 2000:
        p.error("--census needs --steps > 2000")
    if args.worker:
        print(json.dumps(worker(args)))
        return
    results: dict[str, Any] = {"agent": args.agent, "steps": args.steps, "n_envs": args.n_envs,
                               "threads": args.threads, "cpus": os.cpu_count(),
                               "machine": platform.processor() or platform.machine(),
                               "load_1min": round(os.getloadavg()[0], 2), "settings": {}}
    rounds: dict[str, list[dict[str, Any]]] = {name: [] for name in args.settings}
    for _ in range(args.rounds):  # interleaved, so that a change of load hits every setting
        for name in args.settings:
            rounds[name].append(_run_setting(name, args))
    results["settings"] = {name: runs[0] if args.rounds == 1 else runs
                           for name, runs in rounds.items()}
    text = json.dumps(results, indent=2)
    print(text)
    if args.out:
        from sb3_essgg.io import atomic_write_text

        atomic_write_text(args.out, text + "\n")


if __name__ == "__main__":
    main()
