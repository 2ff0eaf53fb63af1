"""One categorical over every combination of a MultiDiscrete action (the thesis's action head).

SB3's ``MultiCategoricalDistribution`` gives ``MultiDiscrete([5, 3])`` two independent heads,
so P(move, rotate) = P(move)·P(rotate) and P(Stop) = P(Pass)·P(no rotation) is a product. The
thesis's policy has one softmax over the 15 (move, rotate) pairs instead (6.2.2).
:class:`JointCategoricalDistribution` is that: a ``CategoricalDistribution`` over
``prod(nvec)`` classes whose actions are the unravelled index (C order, so for ESSGG-v0 the class
of ``(move, rotate)`` is ``move * 3 + rotate``, the env's ``last_action`` code). The env's
action space is unchanged: actions still come out as ``(B, len(nvec))`` integer arrays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from stable_baselines3.common.distributions import CategoricalDistribution


class JointCategoricalDistribution(CategoricalDistribution):
    """A categorical over the ``prod(nvec)`` combinations of a MultiDiscrete action.

    :param nvec: the MultiDiscrete sizes, e.g. ``(5, 3)``.
    """

    def __init__(self, nvec: Sequence[int]) -> None:
        self.nvec = tuple(int(n) for n in nvec)
        super().__init__(int(np.prod(self.nvec)))
        # C-order strides: index = Σ a_i · stride_i
        strides = np.cumprod((1, *self.nvec[:0:-1]))[::-1].copy()
        self._strides = torch.as_tensor(strides, dtype=torch.long)

    def index_of(self, actions: torch.Tensor) -> torch.Tensor:
        """(B,) class index of (B, len(nvec)) actions."""
        strides = self._strides.to(actions.device)
        return (actions.long().reshape(-1, len(self.nvec)) * strides).sum(-1)

    def unravel(self, index: torch.Tensor) -> torch.Tensor:
        """(B, len(nvec)) actions of (B,) class indices."""
        strides = self._strides.to(index.device)
        sizes = torch.as_tensor(self.nvec, device=index.device)
        return (index.long().unsqueeze(-1) // strides) % sizes

    def log_prob(self, actions: torch.Tensor) -> torch.Tensor:
        return self.distribution.log_prob(self.index_of(actions))

    def sample(self) -> torch.Tensor:
        return self.unravel(self.distribution.sample())

    def mode(self) -> torch.Tensor:
        return self.unravel(torch.argmax(self.distribution.probs, dim=1))
