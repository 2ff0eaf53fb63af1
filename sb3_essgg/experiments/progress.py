"""The runner's second progress bar: env steps trained by the runs running in other processes
(local workers, Ray tasks), read from their run folders, since the bar over runs moves only when
one ends (a thesis run is an hour)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from sb3_essgg.experiments.segments import train_log
from sb3_essgg.experiments.specs import RunSpec

#: Seconds between two readings of the run folders.
POLL_S = 10.0


def run_steps(run_dir: Path, timesteps: int) -> int:
    """Env steps the run in ``run_dir`` has trained (its Monitor CSVs' finished episodes; a
    finished run counts whole, a run not started or unreadable yet 0), at most ``timesteps``."""
    if (run_dir / "result.json").is_file():
        return timesteps
    try:
        steps = int(train_log(run_dir)["l"].sum())
    except (FileNotFoundError, ValueError, KeyError, OSError):  # not started, or mid-write
        return 0
    return min(steps, timesteps)


class StepsBar:
    """A tqdm bar over the env steps of the :class:`RunSpec` among ``specs``."""

    def __init__(self, specs: Sequence[Any], out: Path) -> None:
        self.runs = [s for s in specs if isinstance(s, RunSpec)]
        self.out = out
        self.bar = tqdm(total=sum(r.timesteps for r in self.runs), desc="env steps",
                        unit="step", unit_scale=True)
        self.refresh()

    def refresh(self) -> int:
        """Read the run folders again; the steps shown."""
        self.bar.n = sum(run_steps(self.out / "runs" / r.run_id, r.timesteps)
                         for r in self.runs)
        self.bar.refresh()
        return self.bar.n

    def close(self) -> None:
        self.refresh()
        self.bar.close()
