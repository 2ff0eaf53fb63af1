"""Pretrained agents shipped in the package, and the guard they keep on the env.

``sb3_essgg/pretrained/<name>.zip`` is a checkpoint of registry agent ``name`` (its SB3 class
and config are the registry's), ``<name>.json`` the record made when it was shipped: how it was
trained (command, commit) and what it scored on the test kitchens in a fixed evaluation
(``GUARD``: the same scenes, episodes, seed and action mode every time). A change to the env's
semantics (visibility, rewards' inputs, motion, the observation) moves that score, so a test
re-plays the evaluation and compares (:func:`check`).

Usage::

    essgg evaluate --pretrained explorer_quick --episodes 100 --deterministic
    python -m sb3_essgg.pretrained ship explorer_quick logs/ppo/ESSGG-v0_1/ESSGG-v0.zip \\
        --command "essgg train --agent explorer_quick --seed 0"
    python -m sb3_essgg.pretrained check explorer_quick
"""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path
from typing import Any

#: The fixed evaluation a shipped record holds and :func:`check` repeats.
GUARD = {"scenes": "test", "episodes": 30, "seed": 0, "deterministic": True}
#: How far a re-played guard may move before :func:`check` calls the env changed: float
#: rounding in the policy can flip an argmax now and then, a semantic change moves more.
TOLERANCE = {"node_recall": 0.005, "steps": 0.25}


def folder() -> Path:
    """Where the shipped checkpoints are."""
    return Path(str(resources.files("sb3_essgg") / "pretrained"))


def available() -> list[str]:
    """Names of the shipped pretrained agents."""
    return sorted(p.stem for p in folder().glob("*.zip"))


def record(name: str) -> dict[str, Any]:
    """The shipped record of ``name``; ValueError listing the shipped agents."""
    from sb3_essgg.io import read_json

    if name not in available():
        raise ValueError(f"no pretrained agent {name!r}: shipped are {available()}")
    return read_json(folder() / f"{name}.json", f"pretrained record of {name!r}",
                     "reinstall the package")


def load(name: str) -> tuple[Any, dict[str, Any], Path]:
    """(model, config, checkpoint path) of pretrained agent ``name``: the checkpoint loaded
    with its registry agent's SB3 class, the config its registry block."""
    from sb3_essgg.checkpoints import load_algo_checkpoint
    from sb3_essgg.zoo.registry import agent_hyperparams, agent_spec

    record(name)
    path = folder() / f"{name}.zip"
    return load_algo_checkpoint(agent_spec(name).algo, path), agent_hyperparams(name), path


def guard_score(name: str) -> dict[str, float]:
    """Node Recall and steps (means over :data:`GUARD`'s episodes) of ``name`` now, in its
    registry agent's env (visibility rule, step cap, wrappers)."""
    import numpy as np

    from sb3_essgg.checkpoints import make_eval_env
    from sb3_essgg.experiments.episodes import run_episodes

    model, config, _ = load(name)
    env = make_eval_env(config, scenes=GUARD["scenes"])
    try:
        records = run_episodes(env, model, GUARD["episodes"], seed=GUARD["seed"],
                               deterministic=GUARD["deterministic"])
    finally:
        env.close()
    return {"node_recall": float(np.mean([r["node_recall"] for r in records])),
            "steps": float(np.mean([r["steps"] for r in records]))}


def check(name: str) -> dict[str, float]:
    """Re-play the guard of ``name``; AssertionError saying what moved beyond
    :data:`TOLERANCE` (the env's semantics changed, or the checkpoint)."""
    shipped, now = record(name)["guard"], guard_score(name)
    moved = {k: (shipped[k], now[k]) for k in TOLERANCE
             if abs(now[k] - shipped[k]) > TOLERANCE[k]}
    if moved:
        raise AssertionError(f"pretrained {name!r} scores other than shipped on {GUARD}: "
                             f"(shipped, now) {moved}; the env's semantics or the agent changed")
    return now


def ship(name: str, checkpoint: Path, command: str) -> dict[str, Any]:
    """Copy ``checkpoint`` in as ``name`` (atomically) and write its record: the command that
    trained it, the commit, and its guard score."""
    from sb3_essgg.experiments.invocations import git_commit
    from sb3_essgg.io import atomic_write_bytes, atomic_write_json
    from sb3_essgg.zoo.registry import agent_spec

    agent_spec(name)  # a registry agent
    atomic_write_bytes(folder() / f"{name}.zip", Path(checkpoint).read_bytes())
    out = {"agent": name, "command": command, "commit": (git_commit() or {}).get("sha"),
           "guard_evaluation": GUARD, "guard": None}
    atomic_write_json(folder() / f"{name}.json", out)
    out["guard"] = guard_score(name)
    atomic_write_json(folder() / f"{name}.json", out)
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.pretrained",
                                description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    s = sub.add_parser("ship", help="ship a checkpoint as a registry agent's pretrained one")
    s.add_argument("name")
    s.add_argument("checkpoint", type=Path)
    s.add_argument("--command", required=True, help="the command that trained it")
    c = sub.add_parser("check", help="re-play a pretrained agent's guard evaluation")
    c.add_argument("name")
    args = p.parse_args(argv)
    if args.what == "ship":
        print(ship(args.name, args.checkpoint, args.command))
    else:
        print(check(args.name))


__all__ = ["GUARD", "TOLERANCE", "available", "check", "load", "record", "ship"]
