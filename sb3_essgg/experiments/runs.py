"""One run of an experiment: train an agent through the zoo, then evaluate it and its
equal-length baselines on the same episodes (:mod:`.evaluation`; the shared no-learning
baselines: :mod:`.baselines`; the run's spec and identity: :mod:`.specs`; its segments and
checkpoints: :mod:`.segments`).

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
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from sb3_essgg import ENV_ID
from sb3_essgg.experiments.episodes import tables_current
from sb3_essgg.experiments.evaluation import evaluate, evaluate_curve
from sb3_essgg.experiments.identity import differences, settings_hash
from sb3_essgg.experiments.segments import latest_checkpoint, read_progress, trained_episodes
from sb3_essgg.experiments.specs import (
    WORKER_THREADS,
    RunSettingsError,
    RunSpec,
    curve_hash,
)
from sb3_essgg.io import atomic_write_json, atomic_write_text, read_json
from sb3_essgg.zoo.registry import AGENTS


# -- training -----------------------------------------------------------------------------------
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


def _conf_text(spec: RunSpec, episodes_left: int | None = None) -> str:
    """The zoo config file of the run's next segment; with ``episodes_left``, its callbacks
    end with an :class:`~sb3_essgg.callbacks.EpisodeBudget` of that many episodes (a budget
    of this segment only, so not part of the run's settings)."""
    agent = spec.agent_spec()
    if agent == AGENTS.get(spec.agent):  # a registry agent: looked up by name
        block = f"agent_hyperparams(\n    {spec.agent!r}, vision={spec.vision!r},\n"
        imports = "from sb3_essgg.zoo.registry import agent_hyperparams\n"
    else:  # a study's arm: written out, so the file stands alone
        block = f"spec_hyperparams(\n    {agent!r},\n    vision={spec.vision!r},\n"
        imports = "from sb3_essgg.zoo.agent import AgentSpec, spec_hyperparams\n"
    block += f"    overrides={spec.block_overrides()!r})"
    if episodes_left is not None:
        imports = "from sb3_essgg.callbacks import with_episode_budget\n" + imports
        block = f"with_episode_budget({block}, {int(episodes_left)})"
    return (f'"""zoo config of run {spec.run_id} (written by sb3_essgg.experiments)."""\n\n'
            f"{imports}\nhyperparams = {{{ENV_ID!r}: {block}}}\n")


def segment_seed(seed: int, segment: int) -> int:
    """The zoo seed of a run's training segment ``segment`` (0: the first): the run's seed,
    then seeds drawn from ``SeedSequence([seed, segment])``. Not ``seed + segment``: that would
    give seed 1's resumed segment the seed of seed 2's first, two runs training alike."""
    if segment == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(segment)]).generate_state(1)[0] >> 1)


def _budget_left(spec: RunSpec, run_dir: Path, done: int) -> int | None:
    """Training episodes still to run (None: the run's budget is ``timesteps`` alone)."""
    if spec.episodes is None:
        return None
    return max(0, spec.episodes - trained_episodes(run_dir, done))


def train(spec: RunSpec, run_dir: Path, progress_bar: bool = False) -> int:
    """Train (or continue training) the run to ``spec.timesteps`` (or ``spec.episodes``
    training episodes, if set, within them); returns the steps done."""
    from sb3_essgg.train import train_main

    if not (run_dir / "settings.json").is_file():  # before any step: resume checks against it
        new = spec.train_settings()
        atomic_write_json(run_dir / "settings.json", {"settings": new,
                                                      "hash": settings_hash(new)})
    ckpt, done = latest_checkpoint(run_dir)
    episodes_left = _budget_left(spec, run_dir, done)
    if done >= spec.timesteps or episodes_left == 0:
        return done
    conf = run_dir / "conf.py"
    atomic_write_text(conf, _conf_text(spec, episodes_left))
    progress = read_progress(run_dir)
    algo = spec.agent_spec().algo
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
    episodes_left = _budget_left(spec, run_dir, done)
    if done < spec.timesteps and episodes_left != 0:
        left = "" if episodes_left is None else f", {episodes_left} episodes left"
        raise RuntimeError(f"run {spec.run_id}: training stopped at {done} of "
                           f"{spec.timesteps} steps{left} (interrupted?); rerun to resume")
    return done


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
