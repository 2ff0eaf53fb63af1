"""The thesis navigation policy (6.2.2) as SB3 policies: :class:`SequenceActorCriticPolicy`
(actor-critic, for RecurrentA2C) and :class:`SequenceActorPolicy` (actor only, for REINFORCE).

Per step the features extractor (default :class:`~sb3_essgg.features.ESSGGExtractor`) encodes
the observation; a sequence core (:mod:`sb3_essgg.policies.cores`: 2-layer LSTM 512, causal
Transformer, or none) runs over the episode; a shared trunk (two Linear–LayerNorm–ReLU blocks of
512, :mod:`sb3_essgg.policies.trunk`) feeds a policy head and (actor-critic only) a value head of
the same shape (Linear–LayerNorm–ReLU, then SB3's ``action_net`` / ``value_net`` as the final
Linear) over the Discrete / MultiDiscrete action.

Subclasses of SB3's ``ActorCriticPolicy`` with sb3-contrib's recurrent calling convention:
``forward(obs, state, episode_starts)``, ``evaluate_actions(obs, actions, state,
episode_starts)``, ``predict(obs, state=None, episode_start=None, deterministic=False)``.
Subclasses that fix the sequence model (the zoo's ``MultiInputLstmPolicy`` …) are in
:mod:`sb3_essgg.policies.variants`.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from functools import partial
from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_essgg.envs.observation import check_observation_keys
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.policies.cores import SEQUENCE_MODELS, SeqState, make_core
from sb3_essgg.policies.joint_action import JointCategoricalDistribution
from sb3_essgg.policies.trunk import ThesisTrunk, check_activation

NetArch = list[int] | dict[str, list[int]]


class SequenceActorCriticPolicy(ActorCriticPolicy):
    """Actor-critic policy with a sequence core over the episode's history (thesis Figure 17).

    :param observation_space: the env's observation space (``ESSGG-v0``: a ``Dict``).
    :param action_space: ``Discrete`` or ``MultiDiscrete`` (``ESSGG-v0``: MultiDiscrete([5, 3])).
    :param lr_schedule: learning rate schedule (the algorithm passes it; thesis: 1e-4).
    :param sequence_model: the core: ``"lstm"``, ``"transformer"`` or ``"none"`` (feed-forward);
        ``None`` means the class's own (``"lstm"`` here; the variants fix it and reject others).
    :param hidden_dim: LSTM hidden size / Transformer d_model (thesis: 512); unused by ``"none"``.
    :param n_layers: LSTM / Transformer layers (thesis: 2); unused by ``"none"``.
    :param n_heads: attention heads, Transformer only (thesis: 4).
    :param ff_dim: feed-forward width, Transformer only (thesis: 512).
    :param dropout: dropout of the Transformer layers, Transformer only (thesis: 0.1).
    :param context_window: steps a Transformer step attends to, itself included, Transformer only
        (thesis: 40 = ``max_steps``).
    :param trunk_arch: widths of the shared Linear–LayerNorm–activation blocks (thesis:
        (512, 512)).
    :param net_arch: hidden blocks of each head before its final Linear, SB3's convention:
        ``dict(pi=[...], vf=[...])``, or one list for both (thesis: ``dict(pi=[512], vf=[512])``).
    :param activation_fn: activation class of the trunk and head blocks (thesis: ``nn.ReLU``;
        the Transformer's feed-forward keeps PyTorch's ReLU).
    :param ortho_init: SB3's orthogonal init (thesis: off; it would also re-initialise a
        pretrained ResNet inside the features extractor).
    :param use_sde: SB3's gSDE, continuous actions only: must stay ``False``.
    :param log_std_init: SB3's Gaussian log-std, continuous actions only: must stay 0.0.
    :param full_std: SB3's gSDE option, continuous actions only: must stay ``True``.
    :param use_expln: SB3's gSDE option, continuous actions only: must stay ``False``.
    :param squash_output: SB3's gSDE option, continuous actions only: must stay ``False``.
        (These five exist because SB3 saves and reloads them with every policy; ``None``, as
        SB3 saves them, counts as the default.)
    :param features_extractor_class: per-step encoder (thesis: :class:`ESSGGExtractor`).
    :param features_extractor_kwargs: its keyword arguments (e.g. ``vision="cached"``).
    :param share_features_extractor: must be ``True``: actor and critic share one extractor and
        one core (thesis Figure 17).
    :param normalize_images: SB3's division of image observations by 255 (default ``True``).
    :param optimizer_class: optimizer (thesis: Adam).
    :param optimizer_kwargs: its keyword arguments, the learning rate excluded; ``None`` with
        Adam gives SB3's eps 1e-5 plus ``fused=True`` (same update, one kernel for all
        parameters).
    :param joint_action: a MultiDiscrete action as one softmax over all its combinations
        (:class:`~sb3_essgg.policies.joint_action.JointCategoricalDistribution`; the thesis: 15
        (move, rotate) pairs) instead of SB3's independent heads (default ``False``).

    Observations inside one call are ``T × B`` steps flattened time-major (step-major); the
    state and ``episode_starts`` give the layout (see :mod:`sb3_essgg.policies.cores`).
    """

    #: The sequence model every instance of the class builds; ``None``: ``sequence_model`` picks.
    fixed_sequence_model: ClassVar[str | None] = None
    #: Whether the policy has a value head (``False`` for :class:`SequenceActorPolicy`).
    has_critic: ClassVar[bool] = True

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space,
                 lr_schedule: Schedule, sequence_model: str | None = None, hidden_dim: int = 512,
                 n_layers: int = 2, n_heads: int = 4, ff_dim: int = 512, dropout: float = 0.1,
                 context_window: int = 40, trunk_arch: Sequence[int] = (512, 512),
                 net_arch: NetArch | None = None,
                 activation_fn: type[nn.Module] = nn.ReLU, ortho_init: bool = False,
                 use_sde: bool = False, log_std_init: float = 0.0, full_std: bool = True,
                 use_expln: bool = False, squash_output: bool = False,
                 features_extractor_class: type[BaseFeaturesExtractor] = ESSGGExtractor,
                 features_extractor_kwargs: dict[str, Any] | None = None,
                 share_features_extractor: bool = True, normalize_images: bool = True,
                 optimizer_class: type[torch.optim.Optimizer] = torch.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 joint_action: bool = False) -> None:
        name = type(self).__name__
        fixed = self.fixed_sequence_model
        if sequence_model is None:
            sequence_model = fixed or "lstm"
        if sequence_model not in SEQUENCE_MODELS:
            raise ValueError(f"sequence_model={sequence_model!r}: expected one of "
                             f"{SEQUENCE_MODELS}")
        if fixed is not None and sequence_model != fixed:
            raise ValueError(f"{name} builds sequence_model={fixed!r}, got "
                             f"sequence_model={sequence_model!r}: use the generic "
                             "'SequencePolicy' to choose the model")
        if not isinstance(action_space, (spaces.Discrete, spaces.MultiDiscrete)):
            raise ValueError(f"{name}: action_space {action_space} is not supported; expected "
                             "Discrete or MultiDiscrete")
        continuous = dict(use_sde=(use_sde, False), log_std_init=(log_std_init, 0.0),
                          full_std=(full_std, True), use_expln=(use_expln, False),
                          squash_output=(squash_output, False))
        for key, (value, default) in continuous.items():
            if value is not None and value != default:  # SB3 saves None for the gSDE ones
                raise ValueError(f"{name}: {key}={value!r} is a continuous-action option; the "
                                 f"actions here are discrete, leave it at {default!r}")
        if not share_features_extractor:
            raise ValueError(f"{name} shares one extractor and one core between actor and "
                             "critic (thesis Figure 17): share_features_extractor must be True")
        if joint_action and not isinstance(action_space, spaces.MultiDiscrete):
            raise ValueError(f"{name}: joint_action=True needs a MultiDiscrete action space, "
                             f"got {action_space}")
        # Read by _build_mlp_extractor and _build, which the parent constructor calls.
        self.joint_action = bool(joint_action)
        self.sequence_model = sequence_model
        self.core_kwargs = dict(hidden_dim=hidden_dim, n_layers=n_layers, n_heads=n_heads,
                                ff_dim=ff_dim, dropout=dropout, context_window=context_window)
        self.trunk_arch = list(trunk_arch)
        if optimizer_kwargs is None and optimizer_class is torch.optim.Adam:
            # SB3's Adam default (eps 1e-5) with the fused kernel: one pass over all 15 M
            # thesis parameters instead of a Python loop (timing: README, "Training throughput").
            optimizer_kwargs = {"eps": 1e-5, "fused": True}
        super().__init__(observation_space, action_space, lr_schedule,
                         net_arch=self._heads_arch(net_arch),
                         activation_fn=check_activation(activation_fn), ortho_init=ortho_init,
                         features_extractor_class=features_extractor_class,
                         features_extractor_kwargs=features_extractor_kwargs,
                         share_features_extractor=True, normalize_images=normalize_images,
                         optimizer_class=optimizer_class, optimizer_kwargs=optimizer_kwargs)

    def _heads_arch(self, net_arch: NetArch | None) -> NetArch:
        """``net_arch`` as stored (and saved): the thesis heads when ``None``."""
        return net_arch if net_arch is not None else dict(pi=[512], vf=[512])

    def _build_mlp_extractor(self) -> None:
        self.sequence_core = make_core(self.sequence_model, self.features_dim,
                                       **self.core_kwargs)
        arch = self.net_arch
        pi, vf = (arch.get("pi", []), arch.get("vf", [])) if isinstance(arch, dict) else (
            arch, arch)
        self.mlp_extractor = ThesisTrunk(self.sequence_core.out_dim, self.trunk_arch, pi,
                                         vf if self.has_critic else None, self.activation_fn)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(sequence_model=self.sequence_model, trunk_arch=self.trunk_arch,
                    **self.core_kwargs)
        if self.joint_action:  # only when set: configs saved before the option load unchanged
            data["joint_action"] = True
        return data

    def _build(self, lr_schedule: Schedule) -> None:
        self._use_joint_action()
        super()._build(lr_schedule)

    def _use_joint_action(self) -> None:
        """With ``joint_action``, the action distribution is one categorical over the pairs."""
        if self.joint_action:
            self.action_dist = JointCategoricalDistribution(self.action_space.nvec)

    # -- state ----------------------------------------------------------------------------
    def initial_state(self, n_envs: int) -> SeqState:
        """Zero memory for ``n_envs`` episodes (an empty tuple for ``"none"``)."""
        return self.sequence_core.initial_state(n_envs, self.device)

    # -- core computation -----------------------------------------------------------------
    def _latent(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                mask: torch.Tensor | None = None, return_state: bool = True
                ) -> tuple[torch.Tensor, SeqState]:
        """Core outputs of every step in ``obs``.

        :param obs: N steps; N = T·B flattened time-major, or with ``mask`` the N = mask.sum()
            valid entries of a padded (T, B) layout in row-major order.
        :param state: memory before step 0 of each of the B sequences.
        :param episode_starts: (T, B) or, for T = 1, (B,).
        :param mask: optional (T, B) bool of valid (non-padding) entries; padding must follow
            the valid steps of its sequence (it is fed zeros and never read).
        :param return_state: whether the state after the last step is needed (a Transformer
            skips updating its cache otherwise and returns ``state`` unchanged).
        :return: ((N, out_dim) core outputs, state after step T − 1).
        """
        features = self.extract_features(obs)
        starts = episode_starts.reshape(-1, episode_starts.shape[-1]).float()
        steps, batch = starts.shape
        if self.sequence_model == "none":
            return features, ()
        if mask is None:
            seq = features.reshape(steps, batch, -1)
        else:
            seq = features.new_zeros(steps, batch, features.shape[-1])
            seq[mask] = features
        out, state = self.sequence_core(seq, starts, state, return_state)
        out = out.reshape(steps * batch, -1) if mask is None else out[mask]
        return out, state

    def _value(self, latent_vf: torch.Tensor | None) -> torch.Tensor | None:
        return None if latent_vf is None else self.value_net(latent_vf)

    def act(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
            deterministic: bool = False
            ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor, torch.Tensor, SeqState]:
        """One step for B envs: (actions (B, *action shape), values (B, 1) or ``None`` without
        a critic, log_prob (B,), entropy (B,), new state). ``episode_starts`` (B,)."""
        latent, state = self._latent(obs, state, episode_starts.reshape(1, -1))
        latent_pi, latent_vf = self.mlp_extractor(latent)
        dist = self._get_action_dist_from_latent(latent_pi)
        actions = dist.get_actions(deterministic=deterministic)
        log_prob, entropy = dist.log_prob(actions), dist.entropy()
        actions = actions.reshape((-1, *self.action_space.shape))
        return actions, self._value(latent_vf), log_prob, entropy, state

    def forward(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor, SeqState]:
        """(actions, values or ``None``, log_prob, new state), like sb3-contrib's recurrent
        policy."""
        actions, values, log_prob, _, state = self.act(obs, state, episode_starts,
                                                       deterministic)
        return actions, values, log_prob, state

    def evaluate_actions(self, obs: PyTorchObs, actions: torch.Tensor, state: SeqState,
                         episode_starts: torch.Tensor, mask: torch.Tensor | None = None
                         ) -> tuple[torch.Tensor | None, torch.Tensor, torch.Tensor]:
        """Training path over whole sequences: (values (N, 1) or ``None`` without a critic,
        log_prob (N,), entropy (N,)). Layout as in :meth:`_latent`; ``actions`` (N, 2)."""
        latent, _ = self._latent(obs, state, episode_starts, mask, return_state=False)
        latent_pi, latent_vf = self.mlp_extractor(latent)
        dist = self._get_action_dist_from_latent(latent_pi)
        return self._value(latent_vf), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: PyTorchObs, state: SeqState,
                         episode_starts: torch.Tensor) -> tuple[Distribution, SeqState]:
        latent, state = self._latent(obs, state, episode_starts.reshape(1, -1))
        return self._get_action_dist_from_latent(self.mlp_extractor.forward_actor(latent)), state

    def predict_values(self, obs: PyTorchObs, state: SeqState,
                       episode_starts: torch.Tensor) -> torch.Tensor:
        """Values (B, 1) of one step per env."""
        if not self.has_critic:
            raise RuntimeError(f"{type(self).__name__} is actor-only: it has no value head")
        latent, _ = self._latent(obs, state, episode_starts.reshape(1, -1), return_state=False)
        return self.value_net(self.mlp_extractor.forward_critic(latent))

    def _predict(self, observation: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                 deterministic: bool = False) -> tuple[torch.Tensor, SeqState]:
        dist, state = self.get_distribution(observation, state, episode_starts)
        return dist.get_actions(deterministic=deterministic), state

    def obs_to_tensor(self, observation: np.ndarray | dict[str, np.ndarray]
                      ) -> tuple[PyTorchObs, bool]:
        """SB3's conversion, after checking the observation's keys: a missing or unexpected
        key is a ValueError naming them (not a bare KeyError from inside SB3)."""
        check_observation_keys(observation, self.observation_space, f"{type(self).__name__}")
        return super().obs_to_tensor(observation)

    def predict(self, observation: np.ndarray | dict[str, np.ndarray],
                state: tuple[np.ndarray, ...] | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = False
                ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for one observation ((2,)) or a VecEnv batch ((n_envs, 2)) and the next
        state (numpy tuple; ``None`` for ``"none"``). ``state=None`` means zero memory;
        ``episode_start`` (n_envs,) resets it where true, as in RecurrentPPO."""
        self.set_training_mode(False)
        obs, vectorized = self.obs_to_tensor(observation)
        first = obs[next(iter(obs))] if isinstance(obs, dict) else obs
        n_envs = first.shape[0]
        if state is None:
            tstate = self.initial_state(n_envs)
        else:
            tstate = tuple(torch.as_tensor(np.asarray(s), device=self.device) for s in state)
        starts = np.zeros(n_envs, dtype=bool) if episode_start is None else episode_start
        starts_t = torch.as_tensor(np.asarray(starts, dtype=np.float32).reshape(n_envs),
                                   device=self.device)
        with torch.no_grad():
            actions, tstate = self._predict(obs, tstate, starts_t, deterministic)
        actions_np = actions.cpu().numpy().reshape((-1, *self.action_space.shape))
        if not vectorized:
            actions_np = actions_np.squeeze(axis=0)
        out_state = tuple(s.cpu().numpy() for s in tstate) if tstate else None
        return actions_np, out_state


class SequenceActorPolicy(SequenceActorCriticPolicy):
    """:class:`SequenceActorCriticPolicy` without a critic (REINFORCE's policy): no value head
    is built, stored, trained or computed; ``act`` / ``evaluate_actions`` return ``None`` for
    the values and ``predict_values`` raises.

    Arguments as :class:`SequenceActorCriticPolicy`, except:

    :param net_arch: hidden blocks of the policy head before its final Linear: a list, or
        ``dict(pi=[...])`` (thesis: [512]). A ``"vf"`` entry describes a head this policy does
        not have: it is dropped with a warning.
    """

    has_critic: ClassVar[bool] = False

    def _heads_arch(self, net_arch: NetArch | None) -> NetArch:
        if net_arch is None:
            return dict(pi=[512])
        if isinstance(net_arch, dict):
            if "vf" in net_arch:
                # A warning, not an error, so that configs written for both algorithms load.
                warnings.warn(f"{type(self).__name__} has no value head: net_arch['vf']="
                              f"{net_arch['vf']!r} is not used (drop the key)", stacklevel=3)
            return dict(pi=list(net_arch.get("pi", [])))
        return dict(pi=list(net_arch))

    def _build(self, lr_schedule: Schedule) -> None:
        """SB3's ``ActorCriticPolicy._build`` (networks, optional orthogonal init, optimizer)
        without the value head."""
        self._use_joint_action()
        self._build_mlp_extractor()
        self.action_net = self.action_dist.proba_distribution_net(
            latent_dim=self.mlp_extractor.latent_dim_pi)
        self.value_net = None
        if self.ortho_init:  # SB3's gains
            gains = {self.features_extractor: np.sqrt(2), self.mlp_extractor: np.sqrt(2),
                     self.action_net: 0.01}
            for module, gain in gains.items():
                module.apply(partial(self.init_weights, gain=gain))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)
