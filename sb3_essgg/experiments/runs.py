"""One run of an experiment: train an agent through the zoo, then evaluate it and its
equal-length baselines on the same episodes; and the shared no-learning baselines.

A run's folder (``OUT/runs/<run_id>/``)::

    conf.py            the zoo config (calls sb3_essgg.zoo.registry.agent_hyperparams)
    logs/<algo>/ESSGG-v0_<k>/   one zoo experiment per training segment (checkpoints, the
                       Monitor CSV with per-episode node_recall / steps / …, config.yml)
    progress.json      the segments and the steps each started from (resume bookkeeping)
    train.log          what the zoo printed
    tb/                TensorBoard logs (losses, policy entropy, essgg/* episode metrics)
    eval/<split>_<who>.csv     per-episode tables (sb3_essgg.experiments.episodes)
    curve.csv          with ``eval.curve_episodes`` > 0: every checkpoint evaluated
                       (sb3_essgg.experiments.curve)
    result.json        written last: the run is finished

Resume: a run with ``result.json`` is skipped. Otherwise training continues from the newest
checkpoint (the zoo's ``--save-freq`` files or a segment's final model) for the remaining
steps, as a new zoo experiment (``-i CHECKPOINT``); the env and RNG restart from ``seed`` plus
the segment number. Evaluation tables that exist are not recomputed.
"""

from __future__ import annotations

import contextlib
import json
import re
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from sb3_essgg import ENV_ID
from sb3_essgg.experiments.curve import CURVE_COLUMNS
from sb3_essgg.experiments.episodes import play, read_table, write_table
from sb3_essgg.io import atomic_write_json, atomic_write_text
from sb3_essgg.metrics import mean_and_ci
from sb3_essgg.zoo.blocks import MONITOR_KWARGS
from sb3_essgg.zoo.registry import agent_spec


@dataclass(frozen=True)
class EvalConfig:
    """How runs and baselines are evaluated (thesis 7.2: 100 macro-episodes on FloorPlan13–15,
    stochastic policy)."""

    episodes: int = 100
    max_steps: int = 40
    splits: tuple[str, ...] = ("train", "test")
    deterministic: bool = False
    train_window: int = 200  # training episodes averaged for the train table (thesis)
    # "cycle": each kitchen once per round (100 macro-episodes); the same for every agent and
    # baseline, so that one seed gives them all the same episodes.
    scene_sampling: str = "cycle"
    plots: int = 2  # top-down trajectory PNGs of the first episodes of each agent and split
    # > 0: every checkpoint is also evaluated with this many episodes per split (learning
    # curve, sb3_essgg.experiments.curve)
    curve_episodes: int = 0


@dataclass(frozen=True)
class RunSpec:
    """One training run: agent × seed × visibility rule (× warm start)."""

    agent: str
    seed: int
    visibility_update: str
    timesteps: int
    vision: str = "cached"
    overrides: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)
    warm_start: str | None = None
    save_freq: int = 10_000
    eval: EvalConfig = EvalConfig()

    @property
    def run_id(self) -> str:
        tag = "-im" if self.warm_start else ""
        return f"{self.agent}-{self.visibility_update}{tag}-s{self.seed}"

    def block_overrides(self) -> dict[str, Any]:
        """The overrides given to :func:`~sb3_essgg.zoo.registry.agent_hyperparams`."""
        over: dict[str, Any] = json.loads(json.dumps(self.overrides))  # deep copy
        env = over.setdefault("env_kwargs", {})
        env["visibility_update"] = self.visibility_update
        over["monitor_kwargs"] = MONITOR_KWARGS  # the thesis block has it; a tuple for Monitor
        if self.warm_start:
            pk = over.setdefault("policy_kwargs", {})
            pk.setdefault("features_extractor_kwargs", {})["pretrained_encoder"] = \
                self.warm_start
        return over


# -- training -----------------------------------------------------------------------------------
def _zip_steps(path: Path) -> int | None:
    """``num_timesteps`` saved in an SB3 model zip; None for a zip that does not read whole
    (SB3 writes checkpoints in place, so a run killed mid-save leaves a truncated one)."""
    try:
        with zipfile.ZipFile(path) as zf:
            if zf.testzip() is not None:
                return None
            return int(json.loads(zf.read("data"))["num_timesteps"])
    except (OSError, zipfile.BadZipFile, KeyError, ValueError):
        return None


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """Every readable checkpoint of the run's training segments as (total steps trained, path),
    in step order, one per step count (the zoo's ``--save-freq`` files and each segment's final
    model)."""
    found: dict[int, Path] = {}
    for seg in _read_progress(run_dir)["segments"]:
        exp = run_dir / seg["experiment"]
        candidates = sorted(p for p in exp.glob("rl_model_*_steps.zip")
                            if re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name))
        if (exp / f"{ENV_ID}.zip").is_file():
            candidates.append(exp / f"{ENV_ID}.zip")
        for path in candidates:
            steps = _zip_steps(path)
            if steps is not None:
                found.setdefault(seg["offset"] + steps, path)
    return sorted(found.items())


def latest_checkpoint(run_dir: Path) -> tuple[Path | None, int]:
    """(newest checkpoint, total steps trained at it) over the run's training segments."""
    found = checkpoints(run_dir)
    return (found[-1][1], found[-1][0]) if found else (None, 0)


def _read_progress(run_dir: Path) -> dict[str, Any]:
    path = run_dir / "progress.json"
    return json.loads(path.read_text()) if path.is_file() else {"segments": []}


def _conf_text(spec: RunSpec) -> str:
    return (f'"""zoo config of run {spec.run_id} (written by sb3_essgg.experiments)."""\n\n'
            "from sb3_essgg.zoo.registry import agent_hyperparams\n\n"
            f"hyperparams = {{{ENV_ID!r}: agent_hyperparams(\n"
            f"    {spec.agent!r}, vision={spec.vision!r},\n"
            f"    overrides={spec.block_overrides()!r})}}\n")


def train(spec: RunSpec, run_dir: Path, progress_bar: bool = False) -> int:
    """Train (or continue training) the run to ``spec.timesteps``; returns the steps done."""
    from sb3_essgg.zoo.cli import train_main

    conf = run_dir / "conf.py"
    atomic_write_text(conf, _conf_text(spec))
    ckpt, done = latest_checkpoint(run_dir)
    if done >= spec.timesteps:
        return done
    progress = _read_progress(run_dir)
    algo = agent_spec(spec.agent).algo
    logs = run_dir / "logs"
    existing = {p.name for p in (logs / algo).glob(f"{ENV_ID}_*")}
    argv = ["--algo", algo, "--env", ENV_ID, "--conf-file", str(conf),
            "-n", str(spec.timesteps - done), "-f", str(logs),
            "--seed", str(spec.seed + len(progress["segments"])), "--num-threads", "1",
            "--save-freq", str(spec.save_freq), "--eval-freq", "-1", "--verbose", "1",
            "-tb", str(run_dir / "tb")]
    if ckpt is not None:
        argv += ["-i", str(ckpt)]
    if progress_bar:
        argv.append("--progress")
    with open(run_dir / "train.log", "a") as log, contextlib.redirect_stdout(log):
        # The zoo names the new experiment ESSGG-v0_<k+1>; record it before training starts
        # so that its checkpoints count on resume even if this process is killed.
        k = 1 + max((int(n.rsplit("_", 1)[1]) for n in existing), default=0)
        progress["segments"].append({"experiment": f"logs/{algo}/{ENV_ID}_{k}",
                                     "offset": done})
        atomic_write_json(run_dir / "progress.json", progress)
        train_main(argv)
    _, done = latest_checkpoint(run_dir)
    if done < spec.timesteps:
        raise RuntimeError(f"run {spec.run_id}: training stopped at {done} of "
                           f"{spec.timesteps} steps (interrupted?); rerun to resume")
    return done


def train_log(run_dir: Path) -> pd.DataFrame:
    """Per-episode training metrics of all segments in the order the episodes ended (the
    Monitor CSVs of a segment's envs merged by their wall-clock time ``t``), with
    ``env_step``, the cumulative env steps of all envs at each episode's end (approximate
    with several envs: the episodes still running are not counted)."""
    frames = []
    for seg in _read_progress(run_dir)["segments"]:
        parts = [pd.read_csv(path, skiprows=1)
                 for path in sorted((run_dir / seg["experiment"]).glob("*.monitor.csv"))]
        if not parts:
            continue
        df = pd.concat(parts, ignore_index=True).sort_values("t", kind="stable")
        df["env_step"] = seg["offset"] + df["l"].cumsum()
        frames.append(df)
    if not frames:
        raise FileNotFoundError(f"run {run_dir}: no Monitor CSV found")
    return pd.concat(frames, ignore_index=True)


# -- evaluation ---------------------------------------------------------------------------------
def _baseline_env(split: str, ev: EvalConfig, visibility_update: str) -> gym.Env:
    return gym.make(ENV_ID, scenes=split, max_steps=ev.max_steps, observe_rgb=False,
                    visibility_update=visibility_update, scene_sampling=ev.scene_sampling)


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
    from rl_zoo3 import ALGOS

    from sb3_essgg.checkpoints import load_checkpoint, training_config
    from sb3_essgg.zoo import ZOO_ALGOS, register_zoo

    register_zoo(samplers=False)
    cls = {**ALGOS, **ZOO_ALGOS}[agent_spec(spec.agent).algo]
    return load_checkpoint(cls, ckpt), training_config(ckpt.parent)


def _play_model(spec: RunSpec, model: Any, config: dict[str, Any], split: str, episodes: int,
                plot_dir: Path | None = None, plots: int = 0) -> pd.DataFrame:
    """The episode table of ``model`` on ``split``, in its training env layout."""
    from sb3_essgg.checkpoints import make_eval_env

    ev = spec.eval
    env = make_eval_env(config, scenes=split, max_steps=ev.max_steps,
                        visibility_update=spec.visibility_update,
                        scene_sampling=ev.scene_sampling)
    try:
        return play(env, model, episodes, spec.seed, ev.max_steps, ev.deterministic,
                    plot_dir=plot_dir, plots=plots)
    finally:
        env.close()


def _play_baseline(make_agent: Callable[[gym.Env], Any], split: str, ev: EvalConfig,
                   visibility_update: str, seed: int, episodes: int) -> pd.DataFrame:
    """The episode table of a no-learning agent ``make_agent(env)`` on ``split``."""
    env = _baseline_env(split, ev, visibility_update)
    try:
        return play(env, make_agent(env), episodes, seed, ev.max_steps)
    finally:
        env.close()


def evaluate(spec: RunSpec, run_dir: Path) -> dict[str, Any]:
    """Evaluate the trained agent on each split and its equal-length baselines on the same
    episodes; tables under ``eval/``. Returns {split: {who: mean node recall, …}}."""
    ev = spec.eval
    ckpt, _ = latest_checkpoint(run_dir)
    if ckpt is None:
        raise FileNotFoundError(f"run {spec.run_id}: no checkpoint to evaluate")
    model, config = _load_model(spec, ckpt)
    summary: dict[str, Any] = {}
    for split in ev.splits:
        path = run_dir / "eval" / f"{split}_agent.csv"
        if not path.is_file():
            write_table(_play_model(spec, model, config, split, ev.episodes,
                                    plot_dir=run_dir / "eval" / f"{split}_agent",
                                    plots=ev.plots), path)
        agent_df = read_table(path)
        summary[split] = {"agent": float(agent_df["node_recall"].mean()),
                          "agent_steps": float(agent_df["steps"].mean())}
        for who, baseline in equal_length_baselines(agent_df["steps"].mean(), spec.seed,
                                                    ev.max_steps).items():
            bpath = run_dir / "eval" / f"{split}_{who}.csv"
            if not bpath.is_file():
                write_table(_play_baseline(lambda _, b=baseline: b, split, ev,
                                           spec.visibility_update, spec.seed, ev.episodes),
                            bpath)
            summary[split][who] = float(read_table(bpath)["node_recall"].mean())
    return summary


def _mean_ci(values: pd.Series) -> tuple[float, float]:
    mean, half = mean_and_ci(values.to_numpy(dtype=np.float64)[:, None])
    return float(mean[0]), float(half[0])


def evaluate_curve(spec: RunSpec, run_dir: Path) -> pd.DataFrame:
    """Evaluate every checkpoint of ``run_dir`` for the learning curve (the protocol and
    ``curve.csv``: :mod:`sb3_essgg.experiments.curve`); returns the rows of ``curve.csv`` in
    env-step order. An empty frame when ``curve_episodes`` is 0."""
    ev = spec.eval
    if ev.curve_episodes <= 0:
        return pd.DataFrame(columns=CURVE_COLUMNS)
    path = run_dir / "curve.csv"
    rows = pd.read_csv(path).to_dict("records") if path.is_file() else []
    done = {(int(r["env_steps"]), str(r["split"])) for r in rows}
    for steps, ckpt in checkpoints(run_dir):
        todo = [s for s in ev.splits if (steps, s) not in done]
        if not todo:
            continue
        model, config = _load_model(spec, ckpt)
        for split in todo:
            agent = _play_model(spec, model, config, split, ev.curve_episodes)
            walk = equal_length_baselines(agent["steps"].mean(), spec.seed,
                                          ev.max_steps)["random_eq"]
            rand = _play_baseline(lambda _, w=walk: w, split, ev, spec.visibility_update,
                                  spec.seed, ev.curve_episodes)
            recall, recall_ci = _mean_ci(agent["node_recall"])
            walk_recall, walk_ci = _mean_ci(rand["node_recall"])
            rows.append({"env_steps": steps, "split": split, "node_recall": recall,
                         "node_recall_ci95": recall_ci, "steps": float(agent["steps"].mean()),
                         "random_eq": walk_recall, "random_eq_ci95": walk_ci})
            write_table(pd.DataFrame(rows, columns=CURVE_COLUMNS), path)  # resumable per row
    df = pd.DataFrame(rows, columns=CURVE_COLUMNS)
    return df.sort_values(["env_steps", "split"], kind="stable").reset_index(drop=True)


def execute(spec: RunSpec, out: Path, progress_bar: bool = False) -> dict[str, Any]:
    """Train and evaluate one run unless ``result.json`` says it is finished."""
    run_dir = out / "runs" / spec.run_id
    result_path = run_dir / "result.json"
    if result_path.is_file():
        return {"run": spec.run_id, "status": "skipped"}
    run_dir.mkdir(parents=True, exist_ok=True)
    steps = train(spec, run_dir, progress_bar)
    summary = evaluate(spec, run_dir)
    summary["curve_points"] = len(evaluate_curve(spec, run_dir))
    result = {"run": spec.run_id, "status": "done", "steps": steps, "spec": _spec_dict(spec),
              "summary": summary}
    atomic_write_json(result_path, result)
    return result


def _spec_dict(spec: RunSpec) -> dict[str, Any]:
    d = asdict(spec)
    d["run_id"] = spec.run_id
    return d


# -- shared baselines ---------------------------------------------------------------------------
@dataclass(frozen=True)
class BaselineSpec:
    """The no-learning references of one (visibility rule, seed): never-stopping random walk,
    spin-then-walk and the oracle expert, on every evaluation split."""

    seed: int
    visibility_update: str
    eval: EvalConfig = EvalConfig()

    @property
    def run_id(self) -> str:
        return f"baselines-{self.visibility_update}-s{self.seed}"


def execute_baselines(spec: BaselineSpec, out: Path) -> dict[str, Any]:
    """Play the shared baselines (tables under ``OUT/baselines/<run_id>/``) unless done."""
    from sb3_essgg.agents.random_walk import RandomWalkAgent, SpinThenRandomWalkAgent
    from sb3_essgg.expert import ExpertAgent

    folder = out / "baselines" / spec.run_id
    if (folder / "done.json").is_file():
        return {"run": spec.run_id, "status": "skipped"}
    ev = spec.eval
    makers = {"random40": lambda _: RandomWalkAgent(stop_prob=0.0, seed=spec.seed),
              "spin": lambda _: SpinThenRandomWalkAgent(seed=spec.seed),
              "oracle": lambda env: ExpertAgent(env, seed=spec.seed)}  # it reads the env
    for split in ev.splits:
        for who, make in makers.items():
            path = folder / f"{split}_{who}.csv"
            if path.is_file():
                continue
            write_table(_play_baseline(make, split, ev, spec.visibility_update, spec.seed,
                                       ev.episodes), path)
    atomic_write_json(folder / "done.json", {"run": spec.run_id, **asdict(spec)})
    return {"run": spec.run_id, "status": "done"}
