"""A run's training scalars (SB3's TensorBoard logs) as one table, so that an archive keeps
what the report plots from them without the event files.

A run folder holds ``tb/<env>/<Algo>_<k>/events.out.tfevents.*`` while it trains; an archive
(:mod:`.archive`) replaces them by ``scalars.csv.gz``: one row per (log, tag, step) with its
value, ``log`` the event folder relative to ``tb/``. :func:`run_scalars` reads either.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from sb3_essgg.io import atomic_open

#: The archived table of a run's scalars.
SCALARS = "scalars.csv.gz"
COLUMNS = ("log", "tag", "step", "value")


def tb_scalars(run_dir: Path) -> pd.DataFrame:
    """Every scalar of the TensorBoard event files under ``run_dir/tb`` (:data:`COLUMNS`)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    rows = []
    tb = run_dir / "tb"
    for folder in sorted({p.parent for p in tb.rglob("events.out.tfevents.*")}):
        acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})  # 0: keep all
        acc.Reload()
        log = folder.relative_to(tb).as_posix()
        for tag in acc.Tags().get("scalars", []):
            rows += [(log, tag, e.step, e.value) for e in acc.Scalars(tag)]
    return pd.DataFrame(rows, columns=list(COLUMNS))


def run_scalars(run_dir: Path) -> pd.DataFrame:
    """The run's scalars: from its event files, else from its archived :data:`SCALARS`."""
    if any((run_dir / "tb").rglob("events.out.tfevents.*")):
        return tb_scalars(run_dir)
    if (run_dir / SCALARS).is_file():
        return pd.read_csv(run_dir / SCALARS)
    return pd.DataFrame(columns=list(COLUMNS))


def write_scalars(src_run: Path, dst_run: Path) -> bool:
    """Write ``src_run``'s event-file scalars to ``dst_run/scalars.csv.gz`` (atomically); False
    when it has none."""
    table = tb_scalars(src_run)
    if table.empty:
        return False
    with atomic_open(dst_run / SCALARS, "wb") as fh:
        table.to_csv(fh, index=False, compression={"method": "gzip", "mtime": 0})
    return True
