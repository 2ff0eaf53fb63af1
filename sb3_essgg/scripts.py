"""Console entry points (``[project.scripts]`` in pyproject.toml), beside the ``python -m`` forms.

Each runs the module's ``main`` on ``sys.argv`` through :func:`run_command` and discards its return
value (a console script's return value becomes its exit status).

:func:`run_command` is the error boundary of every command line: an error the user caused (a
``ValueError`` such as ``SceneFormatError``, ``CorruptFileError``, ``RunSettingsError``,
``PresetError``, a missing file or folder, a permission, or any exception type this package
defines) prints ``error: <message>`` to stderr and exits with status 1, without a Python
traceback; argparse's usage errors keep their status 2. Other exceptions are bugs and keep
their traceback, and so does every error under ``--debug`` (removed from the command line
before the command parses it) or ``ESSGG_DEBUG=1``.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable
from typing import Any

#: Built-in exception types a user causes from a command line (besides this package's own).
USER_ERRORS = (ValueError, FileNotFoundError, NotADirectoryError, IsADirectoryError,
               PermissionError, FileExistsError)


def user_error(exc: BaseException) -> bool:
    """Whether ``exc`` is a user's error (:data:`USER_ERRORS`, or a type of this package)."""
    return isinstance(exc, USER_ERRORS) or type(exc).__module__.split(".")[0] == "sb3_essgg"


def run_command(entry: Callable[[], Any]) -> None:
    """``entry()``; a user's error becomes one ``error: …`` line on stderr and exit status 1
    (module docstring)."""
    debug = os.environ.get("ESSGG_DEBUG", "") not in ("", "0")
    if "--debug" in sys.argv[1:]:
        sys.argv = [sys.argv[0], *(a for a in sys.argv[1:] if a != "--debug")]
        debug = True
    try:
        entry()
    except Exception as exc:
        if debug or not user_error(exc):
            raise
        message = str(exc).strip() or type(exc).__name__
        print(message if message.startswith("error:") else f"error: {message}",
              file=sys.stderr)
        raise SystemExit(1) from None


#: ``essgg <command>``: command → (module, function, what it does). Each but the zoo's also has
#: a ``python -m`` form; the zoo's are ``python train.py`` / ``enjoy.py`` / ``record_video.py``.
COMMANDS: dict[str, tuple[str, str, str]] = {
    "train": ("sb3_essgg.train", "train_main", "rl-zoo3 training (python train.py)"),
    "tune": ("sb3_essgg.train", "train_main", "rl-zoo3 training with -optimize (Optuna)"),
    "enjoy": ("sb3_essgg.zoo.cli", "enjoy_main", "rl-zoo3 playback (python enjoy.py)"),
    "record-video": ("sb3_essgg.zoo.cli", "record_video_main", "rl-zoo3 video recording"),
    "evaluate": ("sb3_essgg.evaluate", "main", "evaluate an agent or a zoo checkpoint"),
    "run": ("sb3_essgg.experiments.ablation", "main",
            "train, evaluate and report a preset (the experiment runner)"),
    "report": ("sb3_essgg.experiments.report", "main", "the report of an experiment folder"),
    "archive": ("sb3_essgg.experiments.archive", "main", "keep finished runs without checkpoints"),
    "thesis-tables": ("sb3_essgg.experiments.thesis_tables", "main",
                      "Tables 3-7 against the thesis over several reports"),
    "optimal-length": ("sb3_essgg.experiments.optimal_length", "main",
                       "the episode length the thesis reward pays for"),
    "plot": ("sb3_essgg.experiments.training_curve", "main", "Node Recall over training"),
    "tuning-report": ("sb3_essgg.tuning.report", "main", "the report of a tuning study"),
    "demo": ("sb3_essgg.demo", "main", "record expert demonstrations"),
    "generate-demos": ("sb3_essgg.expert.generate", "main", "the imitation data set"),
    "pretrain": ("sb3_essgg.imitation.pretrain", "main", "behavioural cloning of the expert"),
    "compare-warm-start": ("sb3_essgg.experiments.warm_start", "main",
                           "A2C with and without the imitation warm start"),
    "expert-report": ("sb3_essgg.expert.report", "main", "the oracle expert per kitchen"),
    "convert": ("sb3_essgg.scenes.pipeline.convert", "main", "raw recordings to scene files"),
    "build-thor": ("sb3_essgg.scenes.pipeline.build_thor", "main",
                   "a scene file from a live AI2-THOR"),
    "relations": ("sb3_essgg.scenes.pipeline.relations", "main",
                  "re-extract and check the relations"),
    "pretrained": ("sb3_essgg.pretrained", "main",
                   "ship a pretrained agent, or re-play its guard evaluation"),
}


def _main(module: str, function: str = "main") -> None:
    run_command(getattr(importlib.import_module(module), function))


def _command(name: str) -> None:
    module, function, _ = COMMANDS[name]
    _main(module, function)


def essgg() -> None:
    """``essgg <command> [options]``: one command for every tool (:data:`COMMANDS`), as the
    zoo's ``rl_zoo3`` does; ``essgg`` or ``essgg --help`` lists them, ``essgg <command> --help``
    gives the command's own help."""
    names = "\n".join(f"  {name:<20} {what}" for name, (*_, what) in COMMANDS.items())
    usage = f"usage: essgg <command> [options]\n\ncommands:\n{names}"
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(usage)
        return
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"{usage}\n\nerror: unknown command {name!r}", file=sys.stderr)
        raise SystemExit(2)
    if name == "tune" and "-optimize" not in rest and "--optimize-hyperparameters" not in rest:
        rest = ["-optimize", *rest]
    sys.argv = [f"essgg {name}", *rest]
    _command(name)
