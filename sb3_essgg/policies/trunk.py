"""The MLP between the sequence core and the output layers (thesis Figure 17): a shared trunk of
Linear–LayerNorm–activation blocks, then the hidden blocks of the policy head and, for an
actor-critic policy, of the value head. The final Linear layers are SB3's ``action_net`` /
``value_net`` on the policy."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn


def check_activation(activation_fn: object) -> type[nn.Module]:
    """``activation_fn`` if it is a ``torch.nn.Module`` class (SB3's convention), else an error."""
    if not (isinstance(activation_fn, type) and issubclass(activation_fn, nn.Module)):
        raise TypeError(f"activation_fn={activation_fn!r}: expected a torch.nn.Module class "
                        "such as torch.nn.ReLU (the class, not an instance)")
    return activation_fn


def mlp_blocks(in_dim: int, dims: Sequence[int],
               activation_fn: type[nn.Module] = nn.ReLU) -> nn.Sequential:
    """Linear–LayerNorm–``activation_fn`` blocks of widths ``dims``: (N, in_dim) → (N, dims[-1])
    (identity for empty ``dims``)."""
    layers: list[nn.Module] = []
    for d in dims:
        layers += [nn.Linear(in_dim, d), nn.LayerNorm(d), activation_fn()]
        in_dim = d
    return nn.Sequential(*layers)


class ThesisTrunk(nn.Module):
    """Shared MLP trunk + the hidden part of the policy and (optional) value heads, with the
    interface of SB3's ``MlpExtractor`` (``forward``, ``forward_actor``, ``forward_critic``,
    ``latent_dim_pi``, ``latent_dim_vf``).

    (N, in_dim) → ((N, latent_dim_pi), (N, latent_dim_vf)); with ``vf=None`` (an actor-only
    policy) there is no value branch, ``latent_dim_vf`` is 0 and the second output is ``None``.

    :param in_dim: width of the sequence core's output.
    :param trunk: widths of the shared blocks (thesis: (512, 512)).
    :param pi: widths of the policy head's hidden blocks (thesis: [512]).
    :param vf: widths of the value head's hidden blocks (thesis: [512]); ``None``: no critic.
    :param activation_fn: activation class of every block (thesis: ``nn.ReLU``).
    """

    def __init__(self, in_dim: int, trunk: Sequence[int], pi: Sequence[int],
                 vf: Sequence[int] | None, activation_fn: type[nn.Module] = nn.ReLU) -> None:
        super().__init__()
        activation_fn = check_activation(activation_fn)
        self.shared_net = mlp_blocks(in_dim, trunk, activation_fn)
        out = trunk[-1] if trunk else in_dim
        self.policy_net = mlp_blocks(out, pi, activation_fn)
        self.value_net = None if vf is None else mlp_blocks(out, vf, activation_fn)
        self.latent_dim_pi = pi[-1] if pi else out
        self.latent_dim_vf = 0 if vf is None else (vf[-1] if vf else out)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        z = self.shared_net(x)
        return self.policy_net(z), None if self.value_net is None else self.value_net(z)

    def forward_actor(self, x: torch.Tensor) -> torch.Tensor:
        return self.policy_net(self.shared_net(x))

    def forward_critic(self, x: torch.Tensor) -> torch.Tensor:
        if self.value_net is None:
            raise RuntimeError("this trunk has no value head (actor-only policy)")
        return self.value_net(self.shared_net(x))
