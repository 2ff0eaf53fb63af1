"""The log of runner invocations of an experiment folder: ``OUT/invocations.jsonl``.

Each ``python -m sb3_essgg.experiments.ablation`` call appends one JSON line, before any run
starts: ``time`` (UTC, ISO 8601), ``argv``, ``preset_name``, ``preset`` (resolved: the file
with the command-line replacements), ``seeds``, ``shard``, ``commit`` (the package's git
commit and whether its checkout had uncommitted changes; null outside a git checkout),
``plan`` (every run and baseline folder of the whole run list, shards included → the hash of
its settings, :mod:`.identity`) and ``hash`` (of the plan). The report checks the folders
against the latest invocation's plan.
"""

from __future__ import annotations

import json
import subprocess
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sb3_essgg.experiments.identity import canonical_json, settings_hash
from sb3_essgg.io import append_line, read_jsonl

FILE = "invocations.jsonl"
#: What a report records for the commit, preset and times when no invocation is recorded.
UNKNOWN = "provenance unknown"


def git_commit() -> dict[str, Any] | None:
    """``{"sha": …, "dirty": bool}`` of the checkout holding this package, or None."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                cwd=here, capture_output=True, text=True, timeout=10,
                                check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"sha": sha, "dirty": bool(status.strip())}


def append_invocation(out: Path, argv: list[str], preset_name: str, preset: dict[str, Any],
                      specs: list[Any], shard: str | None) -> dict[str, Any]:
    """Append this invocation's record (module docstring) to ``out/invocations.jsonl``;
    ``specs``: the whole run list (``RunSpec`` / ``BaselineSpec``, each with ``settings()``)."""
    plan = {s.run_id: settings_hash(s.settings()) for s in specs}
    record = {"time": datetime.now(UTC).isoformat(timespec="seconds"), "argv": list(argv),
              "preset_name": preset_name, "preset": json.loads(canonical_json(preset)),
              "seeds": list(preset["seeds"]), "shard": shard, "commit": git_commit(),
              "plan": plan, "hash": settings_hash(plan)}
    # shard jobs of a job array append to the same file at once (sb3_essgg.io.append_line)
    append_line(out / FILE, json.dumps(record, sort_keys=True))
    return record


def read_invocations(out: Path) -> list[dict[str, Any]]:
    """The records of ``out/invocations.jsonl``, oldest first ([] if there is none); a torn
    line is skipped with a warning (:func:`sb3_essgg.io.read_jsonl`)."""
    path = Path(out) / FILE
    if not path.is_file():
        return []
    return read_jsonl(path, "invocation log")



def unrecorded(out: Path) -> str:
    """The warning for an experiment folder whose invocation log holds no readable record."""
    path = Path(out) / FILE
    state = "is missing" if not path.is_file() else "holds no readable record"
    return (f"invocation log {str(path)!r} {state}: {UNKNOWN} (the commit, commands and "
            "preset the runs were made with are not recorded); keep the experiment's "
            f"{FILE} beside its runs (archive copies it)")
