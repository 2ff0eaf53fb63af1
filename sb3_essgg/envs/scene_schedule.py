"""Which kitchen each episode of ``ESSGG-v0`` plays (its ``scene_sampling`` argument)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sb3_essgg.scenes.scene import Scene

#: ``"random"``: a kitchen drawn uniformly per episode; ``"cycle"``: each kitchen once per
#: round, the order shuffled per round; ``"fixed"``: each kitchen once per round in the order
#: given (the thesis's macro-episodes: FloorPlan1, 2, 3, 4, 5, 7, 9, 10, 11, 12).
SCENE_SAMPLING = ("random", "cycle", "fixed")


class SceneSchedule:
    """The kitchen of each next episode, drawn with the env's random generator.

    :param scenes: the env's kitchens, in their order.
    :param mode: one of :data:`SCENE_SAMPLING`.
    """

    def __init__(self, scenes: Sequence[Scene], mode: str) -> None:
        if mode not in SCENE_SAMPLING:
            raise ValueError(f"scene_sampling={mode!r}: expected one of {SCENE_SAMPLING}")
        self.scenes, self.mode = list(scenes), mode
        self._round: list[int] = []

    def draw(self, rng: np.random.Generator) -> Scene:
        """The next episode's kitchen."""
        if self.mode == "random":
            return self.scenes[int(rng.integers(len(self.scenes)))]
        if not self._round:
            n = len(self.scenes)
            self._round = list(range(n)) if self.mode == "fixed" else rng.permutation(n).tolist()
        return self.scenes[self._round.pop(0)]
