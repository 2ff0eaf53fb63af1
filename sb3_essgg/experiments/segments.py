"""A run's training segments: ``progress.json``, the checkpoints over all segments, and the
per-episode Monitor log they wrote (what resuming and budgets read; :mod:`.runs` trains)."""

from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path
from typing import Any

import pandas as pd

from sb3_essgg import ENV_ID
from sb3_essgg.io import read_json, read_monitor_csv, table_files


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
    for seg in read_progress(run_dir)["segments"]:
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


def read_progress(run_dir: Path) -> dict[str, Any]:
    path = run_dir / "progress.json"
    if not path.is_file():
        return {"segments": []}
    return read_json(path, "training progress record",
                     f"it lists the run's training segments: delete the run folder "
                     f"{str(run_dir)!r} to retrain the run from scratch")


def train_log(run_dir: Path) -> pd.DataFrame:
    """Per-episode training metrics of all segments in the order the episodes ended (the
    Monitor CSVs of a segment's envs merged by their wall-clock time ``t``), with
    ``env_step``, the cumulative env steps of all envs at each episode's end (approximate
    with several envs: the episodes still running are not counted)."""
    frames = []
    for seg in read_progress(run_dir)["segments"]:
        parts = [read_monitor_csv(path, f"training episodes are lost: delete the run folder "
                                        f"{str(run_dir)!r} to retrain the run")[0]
                 for path in table_files(run_dir / seg["experiment"], "*.monitor.csv")]
        if not parts:
            continue
        df = pd.concat(parts, ignore_index=True).sort_values("t", kind="stable")
        df["env_step"] = seg["offset"] + df["l"].cumsum()
        frames.append(df)
    if not frames:
        raise FileNotFoundError(f"run {run_dir}: no Monitor CSV found")
    return pd.concat(frames, ignore_index=True)


def trained_episodes(run_dir: Path, steps: int) -> int:
    """Training episodes of the run that ended within its first ``steps`` env steps (those
    its newest checkpoint was trained on; later ones of a killed segment are retrained)."""
    if not any(run_dir.glob("logs/*/*/*.monitor.csv*")):  # plain or archived (.gz)
        return 0
    return int((train_log(run_dir)["env_step"] <= steps).sum())
