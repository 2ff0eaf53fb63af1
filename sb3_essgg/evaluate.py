"""Run an agent for N episodes and report the thesis metrics per scene and overall.

Usage::

    python -m sb3_essgg.evaluate --algo a2c -f logs [--exp-id N] [--load-best] \
        --scenes test --episodes 100 [--deterministic] [--out logs/eval]
    python -m sb3_essgg.evaluate --agent random --scenes test --episodes 100 \
        [--visibility-update every_step once_per_pose once_per_position] [--out logs/eval]

A checkpoint runs in an env built with its training ``env_kwargs`` (observation layout), with
``scenes`` from the command line, and ``max_steps`` (default: the training cap, e.g. 200 for
``explorer_full``; 40 for the reference agents), ``visibility_update`` / ``step_penalty`` too
when given.

Prints Node Recall, Mean Steps and Steps-for-Score-1 (mean ± std) per scene and overall, and
with ``--out`` writes ``metrics.json``, ``metrics.csv`` and a few top-down PNGs per setting
(into ``<out>-2``, ``-3``, … when ``--out`` already holds files, unless ``--overwrite``).
``--misses`` also prints which objects were left unseen, by how many poses see them well
(:mod:`sb3_essgg.experiments.misses`), and writes ``misses_<agent>_<rule>.csv``; ``--moves``
counts the steps per kind (moves that succeed or fail, with or without a rotation, the same
failed action repeated; :mod:`sb3_essgg.experiments.moves`) into ``moves_<agent>_<rule>.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import pandas as pd
import torch

from sb3_essgg import ENV_ID  # importing sb3_essgg registers ESSGG-v0
from sb3_essgg.agents import AGENTS, expected_length, make_agent, stop_prob_for_mean_length
from sb3_essgg.envs.graph_state import VISIBILITY_MODES
from sb3_essgg.experiments.episodes import run_episodes, summarise
from sb3_essgg.experiments.misses import MissRecorder, format_summary
from sb3_essgg.experiments.moves import MoveLog, format_moves, move_table
from sb3_essgg.io import atomic_open, atomic_write_json, ensure_writable_dir, fresh_dir
from sb3_essgg.metrics import mean_and_ci, recall_curves
from sb3_essgg.scenes.visibility import VISIBILITY_NAMES, visibility_of
from sb3_essgg.scripts import run_command


def _evaluate(env: gym.Env, agent: Any, args: argparse.Namespace, label: str, mode: str,
              plot_dir: Path | None) -> dict[str, Any]:
    """Run the episodes of one (agent, mode) setting, print its table, return its results."""
    plotted: list[Path] = []
    misses = MissRecorder() if args.misses else None
    if args.moves:
        env = MoveLog(env)

    def on_episode(e: gym.Env, record: dict) -> None:
        if plot_dir is not None and len(plotted) < args.plots:
            plotted.append(plot_dir / f"episode{len(plotted)}_{record['scene']}.png")
            e.unwrapped.top_down(plotted[-1])
        if misses is not None:
            misses(e, record)

    records = run_episodes(env, agent, args.episodes, seed=args.seed,
                           deterministic=args.deterministic, on_episode=on_episode,
                           progress=True)
    summary = summarise(records)
    print(f"\n{label}, visibility_update={mode}, {args.episodes} episodes")
    print(f"{'scene':<12} {'NodeRecall':>16} {'MeanSteps':>16} {'StepsForScore1':>15}")
    for name, m in summary.items():
        print(f"{name:<12} {m['node_recall_mean']:>8.3f} ± {m['node_recall_std']:<5.3f} "
              f"{m['steps_mean']:>8.2f} ± {m['steps_std']:<5.2f} "
              f"{m['steps_for_score_1']:>15.2f}")
    curves = recall_curves([r["recalls"] for r in records], args.max_steps)
    mean, half = mean_and_ci(curves)
    result = {"agent": label, "summary": summary, "recall_curve": mean.tolist(),
              "recall_curve_ci95": half.tolist(), "_curves": curves}
    if misses is not None:
        table = misses.miss_table()
        print(f"\n{label}: objects left unseen, by poses_seen (poses whose single view has "
              f"v ≥ 0.8)\n{format_summary(table)}")
        if args.out is not None:
            with atomic_open(args.out / f"misses_{label}_{mode}.csv", "w", newline="") as fh:
                table.to_csv(fh, index=False)
    if args.moves:
        moves = move_table(env.episodes)
        print(f"\n{label}: steps by kind\n{format_moves(moves)}")
        if args.out is not None:
            with atomic_open(args.out / f"moves_{label}_{mode}.csv", "w", newline="") as fh:
                moves.to_csv(fh)
    return result


def _compare_random(args: argparse.Namespace, mode: str, overrides: dict[str, Any],
                    results: dict[str, Any]) -> None:
    """Run the random walk whose expected length equals the evaluated agent's measured mean
    length (its Stop probability from :func:`stop_prob_for_mean_length`), on the same
    settings and seed; adds it to ``results`` as ``"random"`` with its ``"stop_prob"``."""
    first = next(iter(results.values()))
    length = first["summary"]["overall"]["steps_mean"]
    p = stop_prob_for_mean_length(length, args.max_steps)
    print(f"\nrandom walk of equal mean length: stop_prob={p:.4f}, expected length "
          f"{expected_length(p, args.max_steps):.2f} steps (cap {args.max_steps}) = the "
          f"{first['agent']}'s measured mean {length:.2f}")
    label = "random"
    env = gym.make(ENV_ID, **{"observe_rgb": False, **overrides})
    plot_dir = args.out / f"{label}_{mode}" if args.out else None
    results[label] = _evaluate(env, make_agent("random", seed=args.seed, stop_prob=p), args,
                               label, mode, plot_dir)
    results[label]["stop_prob"] = p
    env.close()


def _write_outputs(out: Path, results: dict[str, Any]) -> None:
    """metrics.json, metrics.csv and per rule recall_after_k_<rule>.png (every agent ± CI)."""
    from sb3_essgg.experiments.plots import recall_after_k

    for mode, by_agent in results.items():
        recall_after_k({label: r.pop("_curves") for label, r in by_agent.items()},
                       f"Node Recall after k steps, visibility_update={mode}",
                       out / f"recall_after_k_{mode}.png")
    atomic_write_json(out / "metrics.json", results)
    rows = [{"agent": r["agent"], "visibility_update": mode, "scene": name, **m}
            for mode, by_agent in results.items() for r in by_agent.values()
            for name, m in r["summary"].items()]
    with atomic_open(out / "metrics.csv", "w", newline="") as fh:
        pd.DataFrame(rows).to_csv(fh, index=False)
    print(f"wrote {out / 'metrics.json'} and metrics.csv")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description="Evaluate an agent on ESSGG-v0.")
    parser.add_argument("--agent", choices=sorted(AGENTS), default="random")
    parser.add_argument("--algo", help="evaluate a zoo checkpoint of this algorithm instead")
    parser.add_argument("--pretrained", metavar="NAME",
                        help="evaluate the package's pretrained agent NAME instead "
                             "(sb3_essgg.pretrained)")
    parser.add_argument("-f", "--folder", default="logs", help="zoo log folder")
    parser.add_argument("--exp-id", type=int, default=0, help="experiment id (0: latest)")
    parser.add_argument("--load-best", action="store_true")
    parser.add_argument("--allow-visibility-change", action="store_true",
                        help="evaluate a checkpoint under another visibility_update mode or "
                             "other visibility parameters than it was trained on")
    parser.add_argument("--visibility", choices=VISIBILITY_NAMES,
                        help="eq. 13-14 parameters of v (default: the checkpoint's, else "
                             "thesis)")
    parser.add_argument("--compare-random", action="store_true",
                        help="also run the random walk of the agent's own measured mean "
                             "length on the same settings")
    parser.add_argument("--stop-prob", type=float, default=1 / 15)
    parser.add_argument("--spin-steps", type=int, default=8)
    parser.add_argument("--budget", type=int,
                        help="frontier agent: episode length in steps, the last one Stop "
                             "(default: only its own stop rule and --max-steps)")
    parser.add_argument("--scenes", nargs="+", default=["test"],
                        help="split name(s) (train/test/all), scene names or .scene.npz paths")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--max-steps", type=int, default=None,
                        help="episode cap (default: the checkpoint's training cap, else 40)")
    parser.add_argument("--step-penalty", type=float)
    parser.add_argument("--visibility-update", nargs="+", choices=VISIBILITY_MODES)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num-threads", type=int, default=1,
                        help="torch threads (default 1, as the runner; -1: torch's default)")
    parser.add_argument("--deterministic", action="store_true")
    parser.add_argument("--out", type=Path, help="folder for metrics.json/csv and PNGs; one "
                        "that already holds files is kept and <out>-2, -3, … is used instead")
    parser.add_argument("--overwrite", action="store_true",
                        help="write into --out even if it already holds files")
    parser.add_argument("--plots", type=int, default=3, help="top-down PNGs per setting")
    parser.add_argument("--misses", action="store_true",
                        help="also report the objects left unseen at each episode's end, by "
                             "how many poses see them well (misses_<agent>_<rule>.csv)")
    parser.add_argument("--moves", action="store_true",
                        help="also count the steps by kind: moves that succeed or fail, with "
                             "or without a rotation, and the same failed action repeated "
                             "(moves_<agent>_<rule>.csv)")
    return parser


def _parse(argv: list[str] | None) -> argparse.Namespace:
    """Parsed flags; out-of-range numbers and an ``--out`` that cannot be written are argparse
    errors here, before any episode runs."""
    parser = _parser()
    args = parser.parse_args(argv)
    for flag, value, least in (("--episodes", args.episodes, 1), ("--seed", args.seed, 0),
                               ("--max-steps", 1 if args.max_steps is None else args.max_steps, 1),
                               ("--plots", args.plots, 0),
                               ("--exp-id", args.exp_id, 0), ("--spin-steps", args.spin_steps, 0)):
        if value < least:
            parser.error(f"{flag} {value}: expected an integer ≥ {least}")
    if not 0.0 <= args.stop_prob <= 1.0:
        parser.error(f"--stop-prob {args.stop_prob}: expected a probability in [0, 1]")
    if args.out is not None:
        fresh = args.out if args.overwrite else fresh_dir(args.out)
        if fresh != args.out:
            print(f"--out {str(args.out)!r} already holds files (another run's output): "
                  f"writing to {str(fresh)!r} instead (--overwrite writes into it)")
            args.out = fresh
        try:
            ensure_writable_dir(args.out, "--out")
        except ValueError as exc:
            parser.error(str(exc))
    return args


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Results as ``{mode: {label: {"agent", "summary", "recall_curve"}}}``."""
    args = _parse(argv)
    if args.num_threads > 0:
        torch.set_num_threads(args.num_threads)
    scenes = args.scenes[0] if len(args.scenes) == 1 else args.scenes
    config: dict[str, Any] = {"env_kwargs": {"observe_rgb": False}}
    if args.algo or args.pretrained:
        from sb3_essgg.checkpoints import check_compatible, load_model, make_eval_env

        if args.pretrained:
            from sb3_essgg import pretrained
            from sb3_essgg.zoo.registry import agent_spec

            model, config, path = pretrained.load(args.pretrained)
            args.algo = agent_spec(args.pretrained).algo
        else:
            model, config, path = load_model(args.algo, args.folder, args.exp_id,
                                             args.load_best)
        print(f"loaded {path}")
    trained = config.get("env_kwargs") or {}
    trained_mode = trained.get("visibility_update", "every_step")
    visibility = args.visibility or (visibility_of(trained) if args.algo else "thesis")
    if args.max_steps is None:
        args.max_steps = int(trained.get("max_steps", 40))
    results: dict[str, Any] = {}
    for mode in args.visibility_update or [trained_mode]:
        overrides: dict[str, Any] = {"scenes": scenes, "max_steps": args.max_steps,
                                     "visibility_update": mode, "visibility": visibility}
        if args.step_penalty is not None:
            overrides["step_penalty"] = args.step_penalty
        agents: list[tuple[str, Any, gym.Env]] = []
        if args.algo:
            env = make_eval_env(config, **overrides)
            check_compatible(model, env, config, args.allow_visibility_change, source=path)
            agents.append((args.algo, model, env))
        else:
            if args.agent == "frontier":
                extra: dict[str, Any] = {"budget": args.budget}
            else:
                extra = {"stop_prob": args.stop_prob}
                if args.agent == "spin":
                    extra["spin_steps"] = args.spin_steps
            agent = make_agent(args.agent, seed=args.seed, **extra)
            agents.append((args.agent, agent,
                           gym.make(ENV_ID, **{**config["env_kwargs"], **overrides})))
        results[mode] = {}
        for label, agent, env in agents:
            plot_dir = args.out / f"{label}_{mode}" if args.out else None
            results[mode][label] = _evaluate(env, agent, args, label, mode, plot_dir)
            env.close()
        if args.compare_random and (args.algo or args.agent != "random"):
            _compare_random(args, mode, overrides, results[mode])
        if len(results[mode]) > 1:
            print(f"\n{'overall (' + mode + ')':<32} {'NodeRecall':>11} {'MeanSteps':>10} "
                  f"{'SfS1':>7}")
            for label, r in results[mode].items():
                m = r["summary"]["overall"]
                print(f"{label:<32} {m['node_recall_mean']:>11.3f} {m['steps_mean']:>10.2f} "
                      f"{m['steps_for_score_1']:>7.2f}")
    if args.out:
        _write_outputs(args.out, results)
    for by_agent in results.values():
        for r in by_agent.values():
            r.pop("_curves", None)
    return results


if __name__ == "__main__":
    run_command(main)
