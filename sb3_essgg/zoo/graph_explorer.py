"""The rl-zoo hyperparameters of the graph explorers (the ``graph_explorer_*`` registry entries).

A graph explorer reads the scene graphs only through the
:class:`~sb3_essgg.features.ESSGGExtractor`'s HGT encoders (no memory map, no image stream) and
keeps its memory in an LSTM: sb3-contrib ``RecurrentPPO`` (the zoo's ``ppo_lstm``) with the
map explorers' recall reward (:class:`~sb3_essgg.envs.explorer_reward.RecallReward`) and their
PPO values (:mod:`sb3_essgg.zoo.explorer`: lr 3e-4, entropy 0.01, value weight 0.5, 4 epochs),
sized small enough to train at a few hundred env steps per second on one CPU thread (HGT width
64, one HGT layer, LSTM 1 × 128, actor and critic 128; the thesis sizes train at ≈ 15).

What the entries vary is named by the arguments: the node frame (world coordinates as in the
thesis, or egocentric ones, :mod:`~sb3_essgg.features.node_frame`), ρ and the training length.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.zoo.blocks import MONITOR_KWARGS, SB3_CALLBACKS, env_kwargs
from sb3_essgg.zoo.explorer import REWARD_WRAPPER


def graph_explorer_hyperparams(node_frame: str = "egocentric", rho: float = 0.003,
                               beta: float = 0.1, n_timesteps: int = 200_000,
                               graph_hidden: int = 64, graph_layers: int = 1,
                               lstm_hidden: int = 128, width: int = 128, n_envs: int = 8,
                               n_steps: int = 64, max_steps: int = 40,
                               visibility_update: str = "every_step") -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` (``--algo ppo_lstm``).

    Args:
        node_frame: ``"world"`` or ``"egocentric"`` node features for the HGT encoders.
        rho / beta: :class:`RecallReward`'s per-step cost and mean-visibility weight.
        n_timesteps: the zoo's default training length (``-n`` replaces it).
        graph_hidden / graph_layers: HGT width and layers of each graph encoder.
        lstm_hidden / width: the LSTM's width (one layer, actor and critic have their own)
            and the ``[width]`` actor and critic heads after it.
        n_envs / n_steps: ``n_envs × n_steps`` env steps per PPO update; minibatches of two
            envs' rollouts (``batch_size = 2 · n_steps``).
        max_steps / visibility_update: the env setting (step cap, visibility rule).
    """
    return {
        "policy": "MultiInputLstmPolicy",
        "n_timesteps": n_timesteps,
        "n_envs": n_envs,
        "n_steps": n_steps,
        "batch_size": 2 * n_steps,
        "n_epochs": 4,
        "learning_rate": 3e-4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.01,
        "vf_coef": 0.5,
        "max_grad_norm": 0.5,
        "policy_kwargs": {
            "features_extractor_class": ESSGGExtractor,
            "features_extractor_kwargs": {"vision": "none", "graph_hidden": graph_hidden,
                                          "graph_layers": graph_layers,
                                          "node_frame": node_frame},
            "lstm_hidden_size": lstm_hidden, "n_lstm_layers": 1,
            "net_arch": {"pi": [width], "vf": [width]},
        },
        "env_kwargs": env_kwargs(max_steps=max_steps, visibility_update=visibility_update),
        "env_wrapper": {REWARD_WRAPPER: {"rho": rho, "beta": beta}},
        "callback": SB3_CALLBACKS,  # the acting memo opens per rollout
        "monitor_kwargs": MONITOR_KWARGS,
    }
