"""The provenance of a report: ``OUT/report/manifest.json``.

Written by :func:`sb3_essgg.experiments.report.write_report` beside ``report.md``, from the
experiment folder's own invocation log (:mod:`.invocations`), so a committed report says how to
make it again:

* ``commit``: the package's git commit of the latest invocation (``{"sha", "dirty"}``), and
  ``commits``: every distinct one the folder's invocations ran (more than one means the runs
  were made by different code);
* ``commands``: each invocation's command line, oldest first, then ``report_command``;
* ``preset``: the latest invocation's resolved preset; ``seeds``: the seeds in the report;
* ``date``: when the report was written (UTC) and ``first_invocation`` / ``last_invocation``;
* ``machine``: OS, CPU model and count, memory, torch version, GPU if any, and
  ``worker_torch_threads``, the threads each run trained and evaluated with.
"""

from __future__ import annotations

import os
import platform
import shlex
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sb3_essgg.experiments.invocations import UNKNOWN, read_invocations
from sb3_essgg.experiments.specs import WORKER_THREADS
from sb3_essgg.io import atomic_write_json

RUNNER = "python -m sb3_essgg.experiments.ablation"
REPORT = "python -m sb3_essgg.experiments.report"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gb() -> float | None:
    try:
        return round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError, AttributeError):
        return None


def machine() -> dict[str, Any]:
    """What the runs ran on: this machine, and the torch threads the runner gives each run
    (not the report process's own)."""
    import torch

    return {"os": platform.platform(), "python": platform.python_version(),
            "cpu": _cpu_model(), "cpu_count": os.cpu_count(), "memory_gb": _memory_gb(),
            "torch": torch.__version__, "worker_torch_threads": WORKER_THREADS,
            "gpu": torch.cuda.get_device_name(0) if torch.cuda.is_available() else None}


def write_manifest(out: Path, report_dir: Path, seeds: list[int],
                   report_argv: list[str]) -> Path:
    """Write ``report_dir/manifest.json`` for the experiment folder ``out`` (module doc)."""
    invocations = read_invocations(out)
    # without a record, the fields it gives say so (the report warns, inventory.unrecorded)
    latest = invocations[-1] if invocations else dict.fromkeys(
        ("commit", "preset_name", "preset", "time"), UNKNOWN)
    commits = []
    for record in invocations:
        if record.get("commit") not in commits:
            commits.append(record.get("commit"))
    manifest = {
        "commit": latest.get("commit"), "commits": commits,
        "commands": [f"{RUNNER} {shlex.join(r['argv'])}" for r in invocations],
        "report_command": f"{REPORT} {shlex.join(report_argv)}",
        "preset_name": latest.get("preset_name"), "preset": latest.get("preset"),
        "seeds": sorted(seeds),
        "first_invocation": invocations[0]["time"] if invocations else UNKNOWN,
        "last_invocation": latest.get("time"),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": machine(),
    }
    path = Path(report_dir) / "manifest.json"
    atomic_write_json(path, manifest)
    return path
