"""Console entry points (``[project.scripts]`` in pyproject.toml), beside the ``python -m`` forms.

Each runs the module's ``main`` on ``sys.argv`` and discards its return value (a console script's
return value becomes its exit status).
"""

from __future__ import annotations

import importlib


def _main(module: str) -> None:
    importlib.import_module(module).main()


def train() -> None:
    """``essgg-train``: ``python train.py`` (rl-zoo3 training)."""
    importlib.import_module("sb3_essgg.zoo.cli").train_main()


def enjoy() -> None:
    """``essgg-enjoy``: ``python enjoy.py`` (rl-zoo3 playback)."""
    importlib.import_module("sb3_essgg.zoo.cli").enjoy_main()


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
    importlib.import_module("sb3_essgg.zoo.cli").record_video_main()
