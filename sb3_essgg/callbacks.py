"""SB3 callbacks: ESSGG episode metrics as TensorBoard scalars, the acting memo's scope for
SB3's own algorithms, and a training budget in episodes."""

from __future__ import annotations

import sys
from contextlib import ExitStack
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_essgg.features.state_memo import acting_memo, close_acting_memo
from sb3_essgg.metrics import steps_for_score_1

#: ``info["episode_metrics"]`` entries logged under ``essgg/…`` (means since the last dump).
LOGGED = ("node_recall", "steps", "edge_recall", "path_length", "move_success_rate")


class EpisodeMetricsCallback(BaseCallback):
    """Log the mean of each finished episode's metrics (Node Recall, steps, edge recall,
    Steps-for-Score-1, …) at every logger dump, as ``essgg/<name>``; also counts episodes."""

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.episodes = 0

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            metrics = info.get("episode_metrics")
            if metrics is None:
                continue
            self.episodes += 1
            for key in LOGGED:
                self.logger.record_mean(f"essgg/{key}", float(metrics[key]))
            # eq. 22 on the means logged since the last dump (one definition of the metric)
            means = self.logger.name_to_value
            self.logger.record("essgg/steps_for_score_1", steps_for_score_1(
                means["essgg/steps"], means["essgg/node_recall"]))
            self.logger.record("essgg/episodes", self.episodes)
        return True


def collecting(model: object) -> bool:
    """Whether a ``collect_rollouts`` of ``model`` (SB3's or a subclass's) is on the calling
    thread's stack: false once it returned or an exception left it."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "collect_rollouts" and frame.f_locals.get("self") is model:
            return True
        frame = frame.f_back
    return False


class ActingMemoCallback(BaseCallback):
    """Turn on the policy's acting memo (:func:`~sb3_essgg.features.state_memo.acting_memo`)
    for each rollout collection of an SB3 algorithm (A2C, PPO, RecurrentPPO with
    :class:`~sb3_essgg.features.ESSGGExtractor`): on from ``on_rollout_start`` to
    ``on_rollout_end`` (SB3 changes no weight in between), emptied and off at the end of the
    rollout and of training. Harmless with this project's algorithms, which enter the scope
    themselves, and with policies without graph encoders.

    An exception escaping ``learn`` mid-rollout (from the env or a callback) reaches no
    callback: the scope is guarded by :func:`collecting`, so it ends as soon as the model's
    ``collect_rollouts`` is no longer running (the next forward or look at ``memo.active``
    finds it closed and empty)."""

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self._scope = ExitStack()

    def _on_training_start(self) -> None:
        close_acting_memo(self.model.policy)  # a scope a forgotten caller left open

    def _on_rollout_start(self) -> None:
        self._scope.close()
        model = self.model
        self._scope.enter_context(acting_memo(model.policy, guard=lambda: collecting(model)))

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self._scope.close()

    def _on_training_end(self) -> None:
        self._scope.close()


class EpisodeBudget(BaseCallback):
    """Stop training once ``max_episodes`` episodes have ended and been trained on (the
    thesis's budget: 1000 macro-episodes = 10,000 episodes).

    It stops at the first step *after* the last budgeted episode ended, so an algorithm that
    updates on complete episodes (REINFORCE, RecurrentA2C with ``n_episodes``) makes its
    update on that episode first; SB3's ``StopTrainingOnMaxEpisodes`` stops at the ending
    step itself, before that update. Give ``learn`` a ``total_timesteps`` that does not bind
    first (e.g. ``max_episodes`` × the step cap).

    :param max_episodes: episodes to train on (≥ 1), counted over all envs.
    """

    def __init__(self, max_episodes: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        if isinstance(max_episodes, bool) or int(max_episodes) < 1:
            raise ValueError(f"max_episodes={max_episodes!r}: expected an integer ≥ 1")
        self.max_episodes = int(max_episodes)
        self.n_episodes = 0

    def _on_step(self) -> bool:
        if self.n_episodes >= self.max_episodes:
            return False
        self.n_episodes += int(np.sum(self.locals["dones"]))
        return True


def with_episode_budget(block: dict[str, Any], max_episodes: int) -> dict[str, Any]:
    """A zoo hyperparameter block whose ``callback`` list ends with an
    :class:`EpisodeBudget` of ``max_episodes`` (the block's own callbacks kept, in order)."""
    callbacks = block.get("callback") or []
    callbacks = list(callbacks) if isinstance(callbacks, list) else [callbacks]
    budget = {f"{EpisodeBudget.__module__}.{EpisodeBudget.__qualname__}":
              {"max_episodes": int(max_episodes)}}
    return {**block, "callback": [*callbacks, budget]}
