"""Evaluating a trained run: the agent on each split and its equal-length random walk and
frontier explorer on the same episodes (``eval/<split>_<who>.csv``), and with
``eval.curve_episodes`` every checkpoint for the learning curve (``curve.csv``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from sb3_essgg import ENV_ID
from sb3_essgg.experiments.curve import CURVE_COLUMNS, read_curve
from sb3_essgg.experiments.episodes import HASH_COLUMN, ensure_table, play, write_table
from sb3_essgg.experiments.segments import checkpoints, latest_checkpoint
from sb3_essgg.experiments.specs import EvalConfig, RunSpec, curve_hash, table_hash
from sb3_essgg.io import stored
from sb3_essgg.metrics import mean_and_ci
from sb3_essgg.scenes import SYMMETRIC_SPLITS


def _baseline_env(split: str, ev: EvalConfig, visibility_update: str,
                  visibility: str = "thesis") -> gym.Env:
    return gym.make(ENV_ID, scenes=split, max_steps=ev.max_steps, observe_rgb=False,
                    visibility_update=visibility_update, scene_sampling=ev.scene_sampling,
                    visibility=visibility)


def equal_length_baselines(mean_steps: float, seed: int, max_steps: int) -> dict[str, Any]:
    """The random walk and the frontier explorer whose mean length matches ``mean_steps``."""
    from sb3_essgg.agents.equal_length import stop_prob_for_mean_length
    from sb3_essgg.agents.frontier import FrontierExplorerAgent
    from sb3_essgg.agents.random_walk import RandomWalkAgent

    length = float(np.clip(mean_steps, 1.0, max_steps))
    return {"random_eq": RandomWalkAgent(stop_prob_for_mean_length(length, max_steps),
                                         seed=seed),
            "frontier_eq": FrontierExplorerAgent(budget=max(1, round(length)), seed=seed)}


def _load_model(spec: RunSpec, ckpt: Path) -> tuple[Any, dict[str, Any]]:
    """(model, training config) of one checkpoint of the run's agent."""
    from sb3_essgg.checkpoints import load_algo_checkpoint, training_config

    return load_algo_checkpoint(spec.agent_spec().algo, ckpt), training_config(ckpt.parent)


def _play_model(spec: RunSpec, model: Any, config: dict[str, Any], split: str, episodes: int,
                plot_dir: Path | None = None, plots: int = 0) -> pd.DataFrame:
    """The episode table of ``model`` on ``split``, in its training env layout."""
    from sb3_essgg.checkpoints import make_eval_env

    ev = spec.eval
    env = make_eval_env(config, scenes=split, max_steps=ev.max_steps,
                        visibility_update=spec.visibility_update,
                        scene_sampling=ev.scene_sampling, visibility=spec.visibility)
    try:
        return play(env, model, episodes, spec.seed, ev.max_steps, ev.deterministic,
                    plot_dir=plot_dir, plots=plots)
    finally:
        env.close()


def play_baseline(make_agent: Callable[[gym.Env], Any], split: str, ev: EvalConfig,
                  visibility_update: str, seed: int, episodes: int,
                  visibility: str = "thesis") -> pd.DataFrame:
    """The episode table of a no-learning agent ``make_agent(env)`` on ``split``."""
    env = _baseline_env(split, ev, visibility_update, visibility)
    try:
        return play(env, make_agent(env), episodes, seed, ev.max_steps)
    finally:
        env.close()


def evaluate(spec: RunSpec, run_dir: Path, trained: str
             ) -> tuple[dict[str, Any], dict[str, str]]:
    """Evaluate the trained agent on each split and its equal-length baselines on the same
    episodes; tables under ``eval/``, computed unless current for the training hash
    ``trained``. Returns ({split: {who: mean node recall, …}}, {table file: its hash})."""
    ev = spec.eval
    ckpt, _ = latest_checkpoint(run_dir)
    if ckpt is None:
        raise FileNotFoundError(f"run {spec.run_id}: no checkpoint to evaluate")
    model, config = _load_model(spec, ckpt)
    summary: dict[str, Any] = {}
    hashes: dict[str, str] = {}
    for split in ev.splits:
        path = run_dir / "eval" / f"{split}_agent.csv"
        hashes[path.name] = table_hash(trained, split, "agent", ev, ev.deterministic)
        agent_df = ensure_table(path, hashes[path.name], ev.episodes,
                                lambda s=split: _play_model(
                                    spec, model, config, s, ev.episodes,
                                    plot_dir=run_dir / "eval" / f"{s}_agent", plots=ev.plots))
        summary[split] = {"agent": float(agent_df["node_recall"].mean()),
                          "agent_steps": float(agent_df["steps"].mean())}
        for who, baseline in equal_length_baselines(agent_df["steps"].mean(), spec.seed,
                                                    ev.max_steps).items():
            bpath = run_dir / "eval" / f"{split}_{who}.csv"
            # They depend on the agent's mean length, hence on its table's settings.
            hashes[bpath.name] = table_hash(trained, split, who, ev, ev.deterministic)
            df = ensure_table(bpath, hashes[bpath.name], ev.episodes,
                              lambda s=split, b=baseline: play_baseline(
                                  lambda _: b, s, ev, spec.visibility_update, spec.seed,
                                  ev.episodes, visibility=spec.visibility))
            summary[split][who] = float(df["node_recall"].mean())
    return summary, hashes


def _mean_ci(values: pd.Series) -> tuple[float, float]:
    mean, half = mean_and_ci(values.to_numpy(dtype=np.float64)[:, None])
    return float(mean[0]), float(half[0])


def evaluate_curve(spec: RunSpec, run_dir: Path, trained: str) -> pd.DataFrame:
    """Evaluate every checkpoint of ``run_dir`` for the learning curve (the protocol and
    ``curve.csv``: :mod:`sb3_essgg.experiments.curve`); returns the rows of ``curve.csv`` in
    env-step order. An empty frame when ``curve_episodes`` is 0. Rows of other settings than
    the training hash ``trained`` and this evaluation config are dropped and recomputed. The
    symmetric splits (``test-d4``) are evaluated on the final model only, not per checkpoint."""
    ev = spec.eval
    if ev.curve_episodes <= 0:
        return pd.DataFrame(columns=CURVE_COLUMNS)
    path = run_dir / "curve.csv"
    columns = [*CURVE_COLUMNS, HASH_COLUMN]
    current = curve_hash(spec, trained)
    rows = [r for r in read_curve(path).to_dict("records")
            if r.get(HASH_COLUMN) == current] if stored(path).is_file() else []
    done = {(int(r["env_steps"]), str(r["split"])) for r in rows}
    for steps, ckpt in checkpoints(run_dir):
        todo = [s for s in ev.splits if (steps, s) not in done and s not in SYMMETRIC_SPLITS]
        if not todo:
            continue
        model, config = _load_model(spec, ckpt)
        for split in todo:
            agent = _play_model(spec, model, config, split, ev.curve_episodes)
            walk = equal_length_baselines(agent["steps"].mean(), spec.seed,
                                          ev.max_steps)["random_eq"]
            rand = play_baseline(lambda _, w=walk: w, split, ev, spec.visibility_update,
                                 spec.seed, ev.curve_episodes, visibility=spec.visibility)
            recall, recall_ci = _mean_ci(agent["node_recall"])
            walk_recall, walk_ci = _mean_ci(rand["node_recall"])
            rows.append({"env_steps": steps, "split": split, "node_recall": recall,
                         "node_recall_ci95": recall_ci, "steps": float(agent["steps"].mean()),
                         "random_eq": walk_recall, "random_eq_ci95": walk_ci,
                         HASH_COLUMN: current})
            write_table(pd.DataFrame(rows, columns=columns), path)  # resumable per row
    df = pd.DataFrame(rows, columns=columns)
    return df.sort_values(["env_steps", "split"], kind="stable").reset_index(drop=True)
