"""SB3 callbacks: ESSGG episode metrics as TensorBoard scalars."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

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
