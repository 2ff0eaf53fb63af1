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


def _main(module: str, function: str = "main") -> None:
    run_command(getattr(importlib.import_module(module), function))


def train() -> None:
    """``essgg-train``: ``python train.py`` (rl-zoo3 training)."""
    _main("sb3_essgg.zoo.cli", "train_main")


def enjoy() -> None:
    """``essgg-enjoy``: ``python enjoy.py`` (rl-zoo3 playback)."""
    _main("sb3_essgg.zoo.cli", "enjoy_main")


def evaluate() -> None:
    """``essgg-evaluate``: ``python -m sb3_essgg.evaluate``."""
    _main("sb3_essgg.evaluate")


def plot_training() -> None:
    """``essgg-plot-training``: ``python -m sb3_essgg.experiments.training_curve``."""
    _main("sb3_essgg.experiments.training_curve")


def tuning_report() -> None:
    """``essgg-tuning-report``: ``python -m sb3_essgg.tuning.report``."""
    _main("sb3_essgg.tuning.report")


def demo() -> None:
    """``essgg-demo``: ``python -m sb3_essgg.demo``."""
    _main("sb3_essgg.demo")


def convert() -> None:
    """``essgg-convert``: ``python -m sb3_essgg.scenes.pipeline.convert``."""
    _main("sb3_essgg.scenes.pipeline.convert")


def build_thor() -> None:
    """``essgg-build-thor``: ``python -m sb3_essgg.scenes.pipeline.build_thor``."""
    _main("sb3_essgg.scenes.pipeline.build_thor")


def relations() -> None:
    """``essgg-relations``: ``python -m sb3_essgg.scenes.pipeline.relations``."""
    _main("sb3_essgg.scenes.pipeline.relations")


def expert_report() -> None:
    """``essgg-expert-report``: ``python -m sb3_essgg.expert.report``."""
    _main("sb3_essgg.expert.report")


def generate_demos() -> None:
    """``essgg-generate-demos``: ``python -m sb3_essgg.expert.generate``."""
    _main("sb3_essgg.expert.generate")


def pretrain() -> None:
    """``essgg-pretrain``: ``python -m sb3_essgg.imitation.pretrain``."""
    _main("sb3_essgg.imitation.pretrain")


def compare_warm_start() -> None:
    """``essgg-compare-warm-start``: ``python -m sb3_essgg.imitation.compare``."""
    _main("sb3_essgg.imitation.compare")


def ablation() -> None:
    """``essgg-ablation``: ``python -m sb3_essgg.experiments.ablation``."""
    _main("sb3_essgg.experiments.ablation")


def report() -> None:
    """``essgg-report``: ``python -m sb3_essgg.experiments.report``."""
    _main("sb3_essgg.experiments.report")


def archive() -> None:
    """``essgg-archive``: ``python -m sb3_essgg.experiments.archive``."""
    _main("sb3_essgg.experiments.archive")


def thesis_tables() -> None:
    """``essgg-thesis-tables``: ``python -m sb3_essgg.experiments.thesis_tables``."""
    _main("sb3_essgg.experiments.thesis_tables")


def optimal_length() -> None:
    """``essgg-optimal-length``: ``python -m sb3_essgg.experiments.optimal_length``."""
    _main("sb3_essgg.experiments.optimal_length")


def record_video() -> None:
    """``essgg-record-video``: ``python record_video.py`` (rl-zoo3 video recording)."""
    _main("sb3_essgg.zoo.cli", "record_video_main")
