"""The tuning flags ``train.py`` adds to the zoo's ``-optimize`` and their defaults.

They are read (and removed) before rl-zoo3 parses ``sys.argv``; with ``-optimize`` three zoo
flags also get this project's defaults when absent: ``--eval-episodes 25`` (the thesis's
blocks), ``--storage sqlite:///<-f>/optuna/essgg.db`` and ``--study-name <algo>-<config>``.
Their numbers go through :mod:`sb3_essgg.arguments`: NaN, infinity, text or a value out of
range is an argparse error naming the flag and the range (exit status 2), before any trial.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_essgg.arguments import count, index, number
from sb3_essgg.tuning.objective import LengthObjective
from sb3_essgg.tuning.storage import default_storage_url
from sb3_essgg.zoo.samplers import SearchSpace

#: Episodes per evaluation block (thesis 6.4.4) when ``--eval-episodes`` is not given.
THESIS_BLOCK = 25


@dataclass(frozen=True)
class TuningOptions:
    """What a tuning run adds to the zoo's ``-optimize``.

    :param seeds_per_trial: K independently seeded runs per trial (thesis: 3); seeds
        ``--seed + k``, the same for every trial, so trials differ by their parameters.
    :param objective: the length factor and score.
    :param last_evals: the score uses the last this many evaluation blocks of each run.
    :param search: what the samplers search.
    :param heartbeat_interval: seconds between heartbeats of a running trial (RDB storage).
    :param grace_period: seconds without heartbeat before a trial is failed (None: 2 × interval).
    :param max_retry: times a heartbeat-failed trial's params are re-queued.
    :param enqueue_defaults: a new study's first trial runs the config's own values of the
        searched parameters (Table 2 for the thesis configs): the baseline of the same protocol.
    """

    seeds_per_trial: int = 1
    objective: LengthObjective = field(default_factory=LengthObjective)
    last_evals: int = 2
    search: SearchSpace = field(default_factory=SearchSpace)
    heartbeat_interval: int = 60
    grace_period: int | None = None
    max_retry: int = 1
    enqueue_defaults: bool = False

    def __post_init__(self) -> None:
        if self.seeds_per_trial < 1:
            raise ValueError(f"--seeds-per-trial {self.seeds_per_trial!r}: expected ≥ 1")
        if self.last_evals < 1:
            raise ValueError(f"--objective-evals {self.last_evals!r}: expected ≥ 1")

    def protocol(self) -> dict[str, Any]:
        """The parts that must agree between the workers of one study (JSON-able)."""
        o = self.objective
        return {"seeds_per_trial": self.seeds_per_trial, "last_evals": self.last_evals,
                "target_steps": o.target_steps, "length_window": o.window,
                "length_floor": o.floor, "eval_policy": "stochastic", **self.search.describe()}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="train.py (tuning flags)", add_help=False,
                                allow_abbrev=False)
    positive = number(float, low=0, low_open=True)
    p.add_argument("--seeds-per-trial", type=count, default=1)
    p.add_argument("--target-steps", type=positive, default=25.0)
    p.add_argument("--length-window", type=positive, default=5.0)
    p.add_argument("--length-floor", type=number(float, low=0, high=1), default=0.9)
    p.add_argument("--objective-evals", type=count, default=2)
    p.add_argument("--step-penalty-range", default="coarse")
    p.add_argument("--sample-lr", action="store_true")
    p.add_argument("--heartbeat-interval", type=count, default=60)  # seconds
    p.add_argument("--grace-period", type=count, default=None)  # seconds
    p.add_argument("--max-retry", type=index, default=1)
    p.add_argument("--enqueue-defaults", action="store_true")
    return p


def _zoo_parser() -> argparse.ArgumentParser:
    # The zoo flags whose defaults change under -optimize (spelled as rl_zoo3.train does).
    p = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    p.add_argument("-optimize", "--optimize-hyperparameters", dest="optimize",
                   action="store_true")
    p.add_argument("--algo", default="ppo")
    p.add_argument("-conf", "--conf-file", dest="conf_file", default=None)
    p.add_argument("-f", "--log-folder", dest="log_folder", default="logs")
    p.add_argument("--eval-episodes", dest="eval_episodes", default=None)
    p.add_argument("--storage", default=None)
    p.add_argument("--study-name", dest="study_name", default=None)
    return p


def split_tuning_argv(argv: list[str]) -> tuple[list[str], TuningOptions]:
    """Remove the tuning flags from ``argv``; return the zoo's argv (with the ``-optimize``
    defaults of the module doc added) and the options."""
    args, zoo_argv = _parser().parse_known_args(argv)
    opts = TuningOptions(
        seeds_per_trial=args.seeds_per_trial,
        objective=LengthObjective(args.target_steps, args.length_window, args.length_floor),
        last_evals=args.objective_evals,
        search=SearchSpace(SearchSpace.parse_step_penalty(args.step_penalty_range),
                           args.sample_lr),
        heartbeat_interval=args.heartbeat_interval, grace_period=args.grace_period,
        max_retry=args.max_retry, enqueue_defaults=args.enqueue_defaults)
    zoo, _ = _zoo_parser().parse_known_args(zoo_argv)
    if zoo.optimize:
        if zoo.eval_episodes is None:
            zoo_argv = [*zoo_argv, "--eval-episodes", str(THESIS_BLOCK)]
        if zoo.storage is None:
            zoo_argv = [*zoo_argv, "--storage", default_storage_url(zoo.log_folder)]
        if zoo.study_name is None:
            conf = Path(zoo.conf_file).stem if zoo.conf_file else zoo.algo
            zoo_argv = [*zoo_argv, "--study-name", f"{zoo.algo}-{conf}"]
    return zoo_argv, opts
