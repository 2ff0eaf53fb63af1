"""Benchmark a trained explorer beside the equal-length random walk and the oracle.

Usage::

    python -m sb3_essgg.explorer_report --run logs/explorer/ppo/ESSGG-v0_1 --episodes 100 \
        --seeds 0 1 2 [--curve] --out results/explorer/run1
    python -m sb3_essgg.explorer_report --baseline oracle --seeds 0 1 2 --out DIR
    PYTHONPATH=<frontier tree> python sb3_essgg/explorer_report.py --baseline frontier \
        --budget 25 22 --seeds 0 1 2 --out DIR

For each split (train, test) and episode seed: the checkpoint's Node Recall and Mean Steps
(stochastic and deterministic actions), then the random walk whose per-step Stop probability p
gives the same expected length, E[L] = (1 − (1 − p)^T) / p with T = ``max_steps``, on the same
start states (same env seed), and optionally the oracle expert. Node Recall is reported as
mean ± 95 % CI (normal approximation, 1.96 · std / √n over episodes). ``--curve`` evaluates
every ``rl_model_<steps>_steps.zip`` of the run (recall vs training env steps). Which of
stochastic / deterministic is "the agent" is chosen on the **train** kitchens only.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.agents import RandomWalkAgent
from sb3_essgg.agents.equal_length import stop_prob_for_mean_length
from sb3_essgg.checkpoints import check_compatible, make_eval_env, training_config
from sb3_essgg.evaluate import run_episodes
from sb3_essgg.io import atomic_open, atomic_write_json
from sb3_essgg.metrics import recall_curve


def summary(records: list[dict[str, Any]]) -> dict[str, float]:
    """Node Recall mean and 95 % CI half-width, Mean Steps, per-episode counts."""
    r = np.array([e["node_recall"] for e in records])
    s = np.array([e["steps"] for e in records])
    return {"node_recall": float(r.mean()), "ci95": float(1.96 * r.std(ddof=1) / np.sqrt(len(r))),
            "mean_steps": float(s.mean()), "episodes": len(r)}


def _pooled(per_seed: list[list[dict[str, Any]]]) -> dict[str, float]:
    return summary([e for recs in per_seed for e in recs])


def evaluate_model(model: Any, config: dict[str, Any], split: str, seeds: list[int],
                   episodes: int, max_steps: int, deterministic: bool) -> list[list[dict]]:
    """Episode records per seed of a checkpoint in its training env layout on ``split``."""
    out = []
    for seed in seeds:
        env = make_eval_env(config, scenes=split, max_steps=max_steps)
        check_compatible(model, env, config)
        out.append(run_episodes(env, model, episodes, seed=seed, deterministic=deterministic))
        env.close()
    return out


def evaluate_agent(make_agent: Any, split: str, seeds: list[int], episodes: int,
                   max_steps: int, visibility_update: str) -> list[list[dict]]:
    """Episode records per seed of a non-learned agent ``make_agent(env, seed)``."""
    out = []
    for seed in seeds:
        env = gym.make("ESSGG-v0", scenes=split, max_steps=max_steps, observe_rgb=False,
                       visibility_update=visibility_update)
        out.append(run_episodes(env, make_agent(env, seed), episodes, seed=seed))
        env.close()
    return out


def _checkpoints(run: Path) -> list[tuple[int, Path]]:
    found = [(int(m.group(1)), p) for p in run.glob("rl_model_*_steps.zip")
             if (m := re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name))]
    return sorted(found) + [(-1, run / "ESSGG-v0.zip")]


def plot_curve(curve: list[dict[str, Any]], splits: list[str], path: Path) -> None:
    """Node Recall (± 95 % CI) and Mean Steps vs training env steps, one line per split."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in curve if isinstance(r["env_steps"], int)]
    x = np.array([r["env_steps"] for r in rows])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for split in splits:
        y = np.array([r[split]["node_recall"] for r in rows])
        ci = np.array([r[split]["ci95"] for r in rows])
        ax1.plot(x, y, marker="o", label=split)
        ax1.fill_between(x, y - ci, y + ci, alpha=0.2)
        ax2.plot(x, [r[split]["mean_steps"] for r in rows], marker="o", label=split)
    ax1.set(xlabel="training env steps", ylabel="Node Recall (stochastic policy)")
    ax2.set(xlabel="training env steps", ylabel="Mean Steps")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)


def _baseline(name: str, budget: int | None) -> Any:
    """``make_agent(env, seed)`` of a non-learned baseline."""
    if name == "oracle":
        from sb3_essgg.expert import ExpertAgent

        return lambda env, seed: ExpertAgent(env, seed=seed)
    if name == "frontier":  # only in trees that have it (the frontier explorer's branch)
        from sb3_essgg.agents import FrontierExplorerAgent

        return lambda env, seed: FrontierExplorerAgent(budget=budget, seed=seed)
    raise ValueError(f"unknown baseline {name!r}: expected 'oracle' or 'frontier'")


def _print(split: str, res: dict[str, Any]) -> None:
    print(f"\n{split}: " + "; ".join(
        f"{k} {v['pooled']['node_recall']:.3f} ± {v['pooled']['ci95']:.3f} in "
        f"{v['pooled']['mean_steps']:.2f} steps" for k, v in res.items()), flush=True)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--run", type=Path, help="zoo run folder of the model to benchmark")
    parser.add_argument("--baseline", choices=("oracle", "frontier"),
                        help="benchmark this non-learned agent instead of a model")
    parser.add_argument("--budget", type=int, nargs="+",
                        help="frontier step budget, one per split (e.g. the model's lengths)")
    parser.add_argument("--visibility-update", default="every_step",
                        help="baseline env's rule (a model uses its training rule)")
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--max-steps", type=int, default=40)
    parser.add_argument("--splits", nargs="+", default=["train", "test"])
    parser.add_argument("--curve", action="store_true", help="evaluate every checkpoint")
    parser.add_argument("--curve-episodes", type=int, default=100)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if (args.run is None) == (args.baseline is None):
        parser.error("give exactly one of --run and --baseline")
    args.out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {"seeds": args.seeds, "episodes_per_seed": args.episodes,
                               "max_steps": args.max_steps}
    if args.baseline:
        budgets = args.budget or [None] * len(args.splits)
        if len(budgets) != len(args.splits):
            parser.error(f"--budget: {len(budgets)} values for {len(args.splits)} splits")
        results.update(baseline=args.baseline, visibility_update=args.visibility_update)
        for split, budget in zip(args.splits, budgets, strict=True):
            recs = evaluate_agent(_baseline(args.baseline, budget), split, args.seeds,
                                  args.episodes, args.max_steps, args.visibility_update)
            curve = recall_curve([e["recalls"] for r in recs for e in r], args.max_steps)
            results[split] = {args.baseline: {"budget": budget, "pooled": _pooled(recs),
                                              "per_seed": [summary(r) for r in recs],
                                              "recall_after_k_steps": curve.tolist()}}
            _print(split, results[split])
        atomic_write_json(args.out / f"{args.baseline}.json", results)
        return results

    import torch
    from rl_zoo3 import ALGOS

    from sb3_essgg.checkpoints import load_checkpoint

    torch.set_num_threads(1)
    config = training_config(args.run)
    mode = (config.get("env_kwargs") or {}).get("visibility_update", "every_step")
    results.update(run=str(args.run), visibility_update=mode)
    model = load_checkpoint(ALGOS[args.algo], args.run / "ESSGG-v0.zip")
    for split in args.splits:
        res: dict[str, Any] = {}
        for det in (False, True):
            recs = evaluate_model(model, config, split, args.seeds, args.episodes,
                                  args.max_steps, det)
            res["deterministic" if det else "stochastic"] = {
                "pooled": _pooled(recs), "per_seed": [summary(r) for r in recs]}
        for label in ("stochastic", "deterministic"):
            length = res[label]["pooled"]["mean_steps"]
            p = stop_prob_for_mean_length(length, args.max_steps)
            recs = evaluate_agent(lambda env, s, p=p: RandomWalkAgent(stop_prob=p, seed=s),
                                  split, args.seeds, args.episodes, args.max_steps, mode)
            res[f"random_equal_length_{label}"] = {"stop_prob": p, "pooled": _pooled(recs),
                                                   "per_seed": [summary(r) for r in recs]}
        results[split] = res
        _print(split, res)
        atomic_write_json(args.out / "benchmark.json", results)
    if args.curve:
        curve = []
        for steps, path in _checkpoints(args.run):
            m = load_checkpoint(ALGOS[args.algo], path)
            row: dict[str, Any] = {"env_steps": steps if steps >= 0 else "final"}
            for split in args.splits:
                recs = evaluate_model(m, config, split, args.seeds[:1], args.curve_episodes,
                                      args.max_steps, False)
                row[split] = _pooled(recs)
            curve.append(row)
            print(row, flush=True)
        results["curve"] = curve
        atomic_write_json(args.out / "benchmark.json", results)
        plot_curve(curve, args.splits, args.out / "learning_curve.png")
    return results


if __name__ == "__main__":
    main()
