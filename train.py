"""rl-zoo training entry point for ESSGG-v0: ``python train.py --algo a2c --env ESSGG-v0 …``.

Imports ``sb3_essgg`` (registers ``ESSGG-v0``), installs this project's Optuna samplers
(:mod:`sb3_essgg.tuning`, which keep the ESSGGExtractor in ``policy_kwargs``), points the zoo at
this repository's ``hyperparams/<algo>.py`` unless ``--conf-file`` is given, then hands over to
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


def config_env_kwargs(argv: list[str]) -> dict:
    """``env_kwargs`` of the ``--conf-file`` (a ``.py`` hyperparams file) in ``argv``, or {}."""
    flag = "--conf-file" if "--conf-file" in argv else "-conf" if "-conf" in argv else None
    if flag is None or not argv[argv.index(flag) + 1].endswith(".py"):
        return {}
    ns: dict = {}
    exec(Path(argv[argv.index(flag) + 1]).read_text(), ns)
    return dict(ns["hyperparams"].get("ESSGG-v0", {}).get("env_kwargs", {}))


def with_eval_env_kwargs(argv: list[str]) -> list[str]:
    """Make the zoo's evaluation env (``--eval-freq``, ``-optimize``) use the config's
    env_kwargs. rl-zoo3 2.9 copies them to the eval env only when they come from
    ``--env-kwargs``; with config-only kwargs it builds a default env whose observations the
    model cannot read."""
    if any(a in argv for a in ("--env-kwargs", "--eval-env-kwargs")):
        return argv
    kwargs = config_env_kwargs(argv)
    return argv + ["--eval-env-kwargs", *(f"{k}:{v!r}" for k, v in kwargs.items())] \
        if kwargs else argv


def main() -> None:
    from rl_zoo3.train import train

    from sb3_essgg.algos import register_zoo
    from sb3_essgg.tuning import register_zoo_samplers

    register_zoo()  # recurrent_a2c, reinforce: before the zoo builds its --algo choices
    register_zoo_samplers()
    sys.argv = [sys.argv[0], *with_eval_env_kwargs(with_default_config(sys.argv[1:]))]
    train()


if __name__ == "__main__":
    main()
