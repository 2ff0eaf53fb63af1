"""What of an experiment folder can be reported, and what cannot and why.

:func:`inventory` reads every run record (``runs/*/result.json``) and baseline record
(``baselines/*/done.json``) and checks them against the plans of the runner invocations
(``invocations.jsonl``, :mod:`.invocations`; a later invocation's hash of a folder replaces an
earlier one): a record with another hash than planned is stale, a planned folder without a
record is missing. Each record lists its tables and their hashes; a table that is missing,
unreadable, of other settings or short of episodes (:func:`~.episodes.check_table`) is left
out. Every left-out item becomes a line of :attr:`Inventory.problems` naming the file and what
to do, so the report says so instead of dropping a row without a word.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from sb3_essgg.experiments.episodes import check_table
from sb3_essgg.experiments.invocations import read_invocations, unrecorded
from sb3_essgg.io import GZ, CorruptFileError, read_json, table_files

RERUN = "rerun the ablation runner with the same options to recompute it"


@dataclass
class Inventory:
    """The reportable records of a folder (``tables``: file name → its table, of current
    tables only) and what was left out."""

    runs: list[dict[str, Any]] = field(default_factory=list)
    baselines: list[dict[str, Any]] = field(default_factory=list)
    tables: dict[Path, dict[str, pd.DataFrame]] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)


def planned(out: Path) -> dict[str, str] | None:
    """Folder name → settings hash over all invocations (later ones win); None without a log."""
    records = read_invocations(out)
    if not records:
        return None
    plan: dict[str, str] = {}
    for rec in records:
        plan.update(rec.get("plan", {}))
    return plan


def _tables(folder: Path, record: dict[str, Any], episodes: int, inv: Inventory) -> None:
    """Load the current tables ``record`` lists (legacy records: every CSV, unchecked)."""
    listed = record.get("tables") or {p.name.removesuffix(GZ): None
                                      for p in table_files(folder, "*.csv")}
    good = inv.tables.setdefault(folder, {})
    for name, expected in sorted(listed.items()):
        df, problem = check_table(folder / name, expected, episodes if expected else None)
        if problem is None:
            good[name] = df
        else:
            inv.problems.append(f"table {str(folder / name)!r} left out: {problem}; {RERUN}")


def _records(out: Path, pattern: str, what: str, plan: dict[str, str] | None,
             inv: Inventory) -> list[dict[str, Any]]:
    found = []
    for path in sorted(out.glob(pattern)):
        try:
            rec = read_json(path, what, f"delete it and {RERUN}")
        except CorruptFileError as err:
            inv.problems.append(str(err))
            continue
        name = path.parent.name
        if plan is not None and name in plan and rec.get("hash") != plan[name]:
            inv.problems.append(
                f"{what} {str(path)!r} left out: finished with other settings (hash "
                f"{str(rec.get('hash'))[:12]}) than the latest invocation planned "
                f"({plan[name][:12]}); {RERUN}")
            continue
        found.append(rec)
    return found


def inventory(out: Path) -> Inventory:
    """The records and current tables of ``out`` that agree with its invocations."""
    out = Path(out)
    inv = Inventory()
    plan = planned(out)
    if plan is None:
        inv.problems.append(unrecorded(out))
    inv.runs = _records(out, "runs/*/result.json", "run record", plan, inv)
    inv.baselines = _records(out, "baselines/*/done.json", "baselines record", plan, inv)
    for rec in inv.runs:
        _tables(out / "runs" / rec["run"] / "eval", rec, rec["spec"]["eval"]["episodes"], inv)
    for rec in inv.baselines:
        _tables(out / "baselines" / rec["run"], rec, rec["eval"]["episodes"], inv)
    if plan is not None:
        have = {p.parent.name for p in (*out.glob("runs/*/result.json"),
                                        *out.glob("baselines/*/done.json"))}
        inv.problems += [f"{name}: planned but not finished (no record in {str(out)!r}); "
                         f"{RERUN}" for name in sorted(set(plan) - have)]
    return inv

