"""rl-zoo training entry point for ESSGG-v0: ``python train.py --algo a2c --env ESSGG-v0 …``.

Imports ``sb3_essgg`` (registers ``ESSGG-v0``), points the zoo at this repository's
``hyperparams/<algo>.py`` unless ``--conf-file`` is given, then hands over to
``rl_zoo3.train.train`` so every zoo flag works (``-n``, ``--seed``, ``-f logs``,
``--eval-freq``, ``--save-freq``, ``-tb``, ``--progress``, ``-params``, ``-optimize`` …).
"""

from __future__ import annotations

import sys
from pathlib import Path

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


def with_default_config(argv: list[str]) -> list[str]:
    """Add ``--conf-file hyperparams/<algo>.py`` when the user gave none and it exists."""
    if "--conf-file" in argv or "-conf" in argv:
        return argv
    algo = next((argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--algo"), "ppo")
    conf = HYPERPARAMS / f"{algo}.py"
    return argv + ["--conf-file", str(conf)] if conf.is_file() else argv


def main() -> None:
    from rl_zoo3.train import train

    sys.argv = [sys.argv[0], *with_default_config(sys.argv[1:])]
    train()


if __name__ == "__main__":
    main()
