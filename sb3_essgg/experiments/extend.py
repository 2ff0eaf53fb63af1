"""Training a finished or interrupted run further (``--extend``): more timesteps, nothing else.

A run folder trained to 200k steps can become the first segments of the same run at 400k: the
runner already trains in segments (each resumes from the last checkpoint with its own seed,
:func:`~sb3_essgg.experiments.runs.segment_seed`), so a longer run is one more segment. What
is allowed is narrow: the recorded training settings must equal the new ones except
``timesteps``, which must grow, and no schedule may depend on the run's length (a ``lin_``
learning rate or clip range would decay over the first length and restart). The run's
``settings.json`` then takes the new settings and keeps the old hash and length in
``extended_from``; its evaluation tables and ``result.json`` become stale by their hashes and
are played again, and the learning curve gains the new checkpoints.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_essgg.experiments.identity import as_plain, flat_settings, settings_hash
from sb3_essgg.experiments.runs import read_run_settings
from sb3_essgg.experiments.segments import checkpoint_files, checkpoints
from sb3_essgg.experiments.specs import RunSpec
from sb3_essgg.io import atomic_write_json

#: Zoo keys whose ``lin_…`` schedules depend on the training length.
_SCHEDULED = ("learning_rate", "clip_range")


def extension_problem(spec: RunSpec, run_dir: Path) -> str | None:
    """Why the run in ``run_dir`` cannot be trained on to ``spec.timesteps``, as a reason
    without the folder's name (None: it can)."""
    if not (run_dir / "settings.json").is_file():
        return "no settings.json to extend"
    old = read_run_settings(run_dir).get("settings") or {}
    new = spec.train_settings()
    a, b = flat_settings(as_plain(old)), flat_settings(as_plain(new))
    other = sorted(k for k in set(a) | set(b) if k != "timesteps" and a.get(k) != b.get(k))
    if other:
        return (f"settings other than timesteps differ "
                f"({', '.join(other[:4])}{' …' if len(other) > 4 else ''})")
    if not int(new["timesteps"]) > int(old.get("timesteps", 0)):
        return (f"needs more timesteps than the {old.get('timesteps')} trained, "
                f"got {new['timesteps']}")
    if (run_dir / "progress.json").is_file() and not checkpoints(run_dir):
        files = [str(p.relative_to(run_dir)) for _, p in checkpoint_files(run_dir)]
        which = (f"every checkpoint is unreadable ({', '.join(files[:4])}"
                 f"{f' and {len(files) - 4} more' if len(files) > 4 else ''})" if files
                 else "it has no checkpoint")
        return (f"{which}, so training on would start again from step 0: --replace to "
                "retrain the run from scratch")
    hyper = new.get("hyperparams", {})
    scheduled = [k for k in _SCHEDULED if str(hyper.get(k, "")).startswith("lin_")]
    if scheduled:
        return (f"{', '.join(scheduled)} follow a schedule over the training length, so a "
                "longer run is not this run trained further")
    return None


def extend_run(spec: RunSpec, run_dir: Path) -> dict[str, Any]:
    """Record ``spec``'s longer training in ``run_dir/settings.json``; ValueError naming the
    folder if :func:`extension_problem` finds a reason not to. Returns the new record."""
    problem = extension_problem(spec, run_dir)
    if problem:
        raise ValueError(f"run folder {str(run_dir)!r}: {problem}")
    old = read_run_settings(run_dir)
    new = spec.train_settings()
    history = [*old.get("extended_from", []),
               {"timesteps": old["settings"]["timesteps"], "hash": old["hash"]}]
    record = {"settings": new, "hash": settings_hash(new), "extended_from": history}
    atomic_write_json(run_dir / "settings.json", record)
    return record
