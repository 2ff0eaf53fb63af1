"""``train.py`` in a subprocess on a tiny config written for the test."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def train_py(folder: Path, algo: str, conf_text: str, steps: int, *extra: str
             ) -> subprocess.CompletedProcess:
    """Write ``conf_text`` to ``folder/conf.py`` and train ``algo`` on it for ``steps`` env
    steps into ``folder/logs`` (seed 0, one torch thread, no evaluation); the run must succeed.
    """
    conf = folder / "conf.py"
    conf.write_text(conf_text)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", algo, "--env", "ESSGG-v0",
           "--conf-file", str(conf), "-n", str(steps), "-f", str(folder / "logs"), "--seed", "0",
           "--eval-freq", "-1", *extra]
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return proc
