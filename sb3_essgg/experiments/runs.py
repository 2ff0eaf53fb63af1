"""One run of an experiment: train an agent through the zoo, then evaluate it and its
equal-length baselines on the same episodes (the shared no-learning baselines:
:mod:`.baselines`; the run's spec and identity: :mod:`.specs`).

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
    settings.json      the training settings and their hash, written before training starts
    result.json        written last: the run is finished (settings, hash, its tables' hashes)

Resume: a run whose ``result.json`` has this spec's hash and whose tables are all current is
skipped. A run folder trained with other settings is refused
(:class:`~.specs.RunSettingsError`: the folder and the differing settings). Otherwise
training continues from the newest checkpoint (the zoo's ``--save-freq`` files or a
segment's final model) for the remaining steps, as a new zoo experiment (``-i CHECKPOINT``);
the env and RNG restart from a seed of its own (:func:`segment_seed`). Evaluation tables that are
current are kept; missing, unreadable, stale or short ones are recomputed (with a warning
saying why).
"""

from __future__ import annotations

import contextlib
import json
import re
import zipfile
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from sb3_essgg import ENV_ID
from sb3_essgg.experiments.curve import CURVE_COLUMNS, read_curve
from sb3_essgg.experiments.episodes import (
    HASH_COLUMN,
    ensure_table,
    play,
    tables_current,
    write_table,
)
from sb3_essgg.experiments.identity import differences, settings_hash
from sb3_essgg.experiments.specs import (
    WORKER_THREADS,
    EvalConfig,
    RunSettingsError,
    RunSpec,
    curve_hash,
    table_hash,
)
from sb3_essgg.io import atomic_write_json, atomic_write_text, read_json, read_monitor_csv
from sb3_essgg.metrics import mean_and_ci
from sb3_essgg.scenes import SYMMETRIC_SPLITS
from sb3_essgg.zoo.registry import agent_spec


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


def checkpoint_files(run_dir: Path) -> list[tuple[int, Path]]:
    """(segment offset, path) of every checkpoint file of the run's training segments, readable
    or not (the zoo's ``--save-freq`` files and each segment's final model)."""
    files = []
    for seg in _read_progress(run_dir)["segments"]:
        exp = run_dir / seg["experiment"]
        candidates = sorted(p for p in exp.glob("rl_model_*_steps.zip")
                            if re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name))
        if (exp / f"{ENV_ID}.zip").is_file():
            candidates.append(exp / f"{ENV_ID}.zip")
        files += [(seg["offset"], path) for path in candidates]
    return files


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """Every readable checkpoint of :func:`checkpoint_files` as (total steps trained, path), in
    step order, one per step count."""
    found: dict[int, Path] = {}
    for offset, path in checkpoint_files(run_dir):
        steps = _zip_steps(path)
        if steps is not None:
            found.setdefault(offset + steps, path)
    return sorted(found.items())


def latest_checkpoint(run_dir: Path) -> tuple[Path | None, int]:
    """(newest checkpoint, total steps trained at it) over the run's training segments."""
    found = checkpoints(run_dir)
    return (found[-1][1], found[-1][0]) if found else (None, 0)


def _read_progress(run_dir: Path) -> dict[str, Any]:
    path = run_dir / "progress.json"
    if not path.is_file():
        return {"segments": []}
    return read_json(path, "training progress record",
                     f"it lists the run's training segments: delete the run folder "
                     f"{str(run_dir)!r} to retrain the run from scratch")


def read_run_settings(run_dir: Path) -> dict[str, Any]:
    """The run's ``settings.json`` record (``settings``, ``hash``, ``extended_from`` if the run
    was extended); a corrupt file is a :class:`~sb3_essgg.io.CorruptFileError`."""
    return read_json(run_dir / "settings.json", "run settings record",
                     f"delete the run folder {str(run_dir)!r} to retrain the run")


def trained_conflict(spec: RunSpec, run_dir: Path) -> str | None:
    """Why ``run_dir`` cannot be continued or reused as ``spec`` (training there used other
    settings, or predates recorded settings), or None."""
    if (run_dir / "settings.json").is_file():
        old = read_run_settings(run_dir)
        new = spec.train_settings()
        if old.get("hash") == settings_hash(new):
            return None
        return (f"run folder {str(run_dir)!r} was trained with other settings (hash "
                f"{str(old.get('hash'))[:12]}, this invocation {settings_hash(new)[:12]}: "
                f"{differences(old.get('settings'), new)})")
    if (run_dir / "progress.json").is_file():
        return (f"run folder {str(run_dir)!r} holds training whose settings were not "
                "recorded (written by an earlier sb3_essgg)")
    return None


def _conf_text(spec: RunSpec) -> str:
    return (f'"""zoo config of run {spec.run_id} (written by sb3_essgg.experiments)."""\n\n'
            "from sb3_essgg.zoo.registry import agent_hyperparams\n\n"
            f"hyperparams = {{{ENV_ID!r}: agent_hyperparams(\n"
            f"    {spec.agent!r}, vision={spec.vision!r},\n"
            f"    overrides={spec.block_overrides()!r})}}\n")


def segment_seed(seed: int, segment: int) -> int:
    """The zoo seed of a run's training segment ``segment`` (0: the first): the run's seed,
    then seeds drawn from ``SeedSequence([seed, segment])``. Not ``seed + segment``: that would
    give seed 1's resumed segment the seed of seed 2's first, two runs training alike."""
    if segment == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(segment)]).generate_state(1)[0] >> 1)


def train(spec: RunSpec, run_dir: Path, progress_bar: bool = False) -> int:
    """Train (or continue training) the run to ``spec.timesteps``; returns the steps done."""
    from sb3_essgg.zoo.cli import train_main

    conf = run_dir / "conf.py"
    atomic_write_text(conf, _conf_text(spec))
    if not (run_dir / "settings.json").is_file():  # before any step: resume checks against it
        new = spec.train_settings()
        atomic_write_json(run_dir / "settings.json", {"settings": new,
                                                      "hash": settings_hash(new)})
    ckpt, done = latest_checkpoint(run_dir)
    if done >= spec.timesteps:
        return done
    progress = _read_progress(run_dir)
    algo = agent_spec(spec.agent).algo
    logs = run_dir / "logs"
    existing = {p.name for p in (logs / algo).glob(f"{ENV_ID}_*")}
    argv = ["--algo", algo, "--env", ENV_ID, "--conf-file", str(conf),
            "-n", str(spec.timesteps - done), "-f", str(logs),
            "--seed", str(segment_seed(spec.seed, len(progress["segments"]))),
            "--num-threads", str(WORKER_THREADS),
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
        parts = [read_monitor_csv(path, f"training episodes are lost: delete the run folder "
                                        f"{str(run_dir)!r} to retrain the run")[0]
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


def play_baseline(make_agent: Callable[[gym.Env], Any], split: str, ev: EvalConfig,
                  visibility_update: str, seed: int, episodes: int) -> pd.DataFrame:
    """The episode table of a no-learning agent ``make_agent(env)`` on ``split``."""
    env = _baseline_env(split, ev, visibility_update)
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
                                  ev.episodes))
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
            if r.get(HASH_COLUMN) == current] if path.is_file() else []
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
                                 spec.seed, ev.curve_episodes)
            recall, recall_ci = _mean_ci(agent["node_recall"])
            walk_recall, walk_ci = _mean_ci(rand["node_recall"])
            rows.append({"env_steps": steps, "split": split, "node_recall": recall,
                         "node_recall_ci95": recall_ci, "steps": float(agent["steps"].mean()),
                         "random_eq": walk_recall, "random_eq_ci95": walk_ci,
                         HASH_COLUMN: current})
            write_table(pd.DataFrame(rows, columns=columns), path)  # resumable per row
    df = pd.DataFrame(rows, columns=columns)
    return df.sort_values(["env_steps", "split"], kind="stable").reset_index(drop=True)


def execute(spec: RunSpec, out: Path, progress_bar: bool = False) -> dict[str, Any]:
    """Train and evaluate one run unless ``result.json`` says it is finished with this spec's
    settings and its tables are current; :class:`RunSettingsError` if the run folder was
    trained with other settings."""
    run_dir = out / "runs" / spec.run_id
    conflict = trained_conflict(spec, run_dir)
    if conflict:
        raise RunSettingsError(f"{conflict}; use a fresh --out, or --replace to move the old "
                               "run folder aside")
    settings = spec.settings()
    run_hash, trained = settings_hash(settings), settings_hash(settings["train"])
    result_path = run_dir / "result.json"
    if result_path.is_file():
        old = read_json(result_path, "run record",
                        "delete it and rerun to re-evaluate the run (training is kept)")
        if old.get("hash") == run_hash and tables_current(run_dir / "eval",
                                                          old.get("tables", {}),
                                                          spec.eval.episodes):
            return {"run": spec.run_id, "status": "skipped"}
    run_dir.mkdir(parents=True, exist_ok=True)
    steps = train(spec, run_dir, progress_bar)
    summary, tables = evaluate(spec, run_dir, trained)
    summary["curve_points"] = len(evaluate_curve(spec, run_dir, trained))
    result = {"run": spec.run_id, "status": "done", "steps": steps, "spec": _spec_dict(spec),
              "summary": summary, "settings": settings, "hash": run_hash, "tables": tables,
              "curve": curve_hash(spec, trained) if spec.eval.curve_episodes > 0 else None}
    atomic_write_json(result_path, result)
    return result


def _spec_dict(spec: RunSpec) -> dict[str, Any]:
    d = asdict(spec)
    d["run_id"] = spec.run_id
    return d
