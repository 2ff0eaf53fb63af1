"""``python train.py`` / ``essgg train``: rl-zoo3's training with this project's algorithms
registered, the agent registry's ``--agent`` and the length-calibrated tuning of ``-optimize``
(:mod:`sb3_essgg.tuning`); the flags it adds are in :mod:`sb3_essgg.zoo.cli`. Above both the zoo
glue and the tuning, which it joins."""

from __future__ import annotations

import functools
import sys
import tempfile
from typing import Any

from sb3_essgg.zoo.cli import (
    agent_parser,
    with_agent_config,
    with_default_threads,
    with_eval_env_kwargs,
)


def train_main(argv: list[str] | None = None) -> None:
    """``python train.py …``: the zoo's training with this project's algorithms registered."""
    import rl_zoo3.train as zoo_train

    from sb3_essgg.tuning.manager import TuningExperimentManager
    from sb3_essgg.tuning.options import split_tuning_argv
    from sb3_essgg.zoo.registration import register_zoo

    argv = sys.argv[1:] if argv is None else argv
    register_zoo()  # recurrent_a2c, reinforce: before the zoo builds its --algo choices
    if "-h" in argv or "--help" in argv:
        _print_help(zoo_train.train)
    with tempfile.TemporaryDirectory(prefix="essgg-agent-") as folder:
        try:
            argv = with_default_threads(with_eval_env_kwargs(with_agent_config(argv, folder)))
        except (ValueError, FileNotFoundError) as err:
            raise SystemExit(f"train.py: {err}") from None
        # The tuning flags (--seeds-per-trial, …) are ours: removed before the zoo parses argv.
        zoo_argv, tuning = split_tuning_argv(argv)
        sys.argv = [sys.argv[0], *zoo_argv]
        zoo_manager = zoo_train.ExperimentManager
        zoo_train.ExperimentManager = functools.partial(TuningExperimentManager, tuning=tuning)
        try:
            zoo_train.train()
        finally:
            zoo_train.ExperimentManager = zoo_manager


def _print_help(zoo_train: Any) -> None:
    """The zoo's ``--help``, then the flags this module and the tuning add; exits."""
    from sb3_essgg.tuning.options import _parser as tuning_parser

    sys.argv = [sys.argv[0], "--help"]
    try:
        zoo_train()
    except SystemExit:
        pass
    print("\nsb3_essgg additions:")
    print(agent_parser().format_help().split("\n", 1)[1].strip("\n"))
    print("\ntuning flags (with -optimize; sb3_essgg.tuning.options):")
    print(tuning_parser().format_help().split("\n\n", 1)[1].rstrip())
    raise SystemExit(0)
