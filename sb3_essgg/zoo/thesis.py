"""The four agents of the thesis's ablation (6.5) as rl-zoo hyperparameter blocks.

Table 8 (shared): Adam lr 1e-4, γ 0.99, gradient clip 0.5, 40-step episodes, LSTM 2 × 512,
Transformer 2 layers / d_model 512 / 4 heads / feed-forward 512 / dropout 0.1, MLP 512.
Table 2 (per agent): step penalty ρ; A2C β_val 1, β_ent 0.03; REINFORCE has no critic and no
entropy term.

The blocks follow the thesis's code, not only its text (``protocol="thesis"``, the default):

* one update after every episode (``n_episodes=1``): A2C with Monte-Carlo returns, the step
  cap treated as the end, A = G − V; REINFORCE with the returns normalised within the episode
  (``normalize_returns="episode"``, (G − mean) / max(std, 0.01));
* one softmax over the 15 (move, rotate) pairs (``joint_action``);
* the thesis's visibility parameters on every kitchen, the ten training kitchens in a fixed
  order (``scene_sampling="fixed"``: one macro-episode is one episode in each), a single worker
  (``n_envs=1``), S_0 without the start view's recall (``credit_start_view``);
* the budget is 1000 macro-episodes = 10,000 episodes (:data:`THESIS_EPISODES`: an
  :class:`~sb3_essgg.callbacks.EpisodeBudget` in the block, ``n_timesteps`` 400k only caps it;
  the runner's preset ``episodes`` keeps the count across resumed segments), the
  imitation-pretrained encoder as warm start (``--imitation-warm-start``).

``protocol="sb3"`` gives what these blocks were before: SB3-style updates (A2C on 40-step
rollouts across episode boundaries with the time-limit bootstrap; REINFORCE on 10 episodes
normalised over the batch), two independent action heads, kitchens shuffled per round, S_0
with the start view, 266k env steps. The visibility parameters are apart from it: the runs of
that time also had the recorded ones (``visibility="recorded"``).

Choices the thesis leaves open: the ResNet18 is frozen and its features cached per pose
(``vision="cached"``) or left out (``"none"``) instead of fine-tuned — see
:func:`thesis_hyperparams`.
"""

from __future__ import annotations

import copy
from typing import Any

from sb3_essgg.callbacks import with_episode_budget
from sb3_essgg.zoo.blocks import (
    CACHED_VISION,
    METRICS_CALLBACK,
    MONITOR_KWARGS,
    TABLE_8,
    env_kwargs,
)

#: Table 2: step penalty ρ per (algorithm, sequence model).
STEP_PENALTY = {("recurrent_a2c", "lstm"): 0.014, ("recurrent_a2c", "transformer"): 0.013,
                ("reinforce", "lstm"): 0.071, ("reinforce", "transformer"): 0.037}
#: 1000 macro-episodes × 10 kitchens × ≈ 26.6 steps (thesis 7.2, episodes calibrated to ≈ 25).
THESIS_TIMESTEPS = 266_000
#: The thesis's budget: 1000 macro-episodes of one episode in each of the ten kitchens.
THESIS_EPISODES = 10_000
#: The ``protocol`` choices of :func:`thesis_hyperparams`.
PROTOCOLS = ("thesis", "sb3")


def thesis_hyperparams(algo: str, sequence_model: str, vision: str = "cached",
                       protocol: str = "thesis", rho: float | None = None) -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` of one thesis agent.

    Args:
        algo: ``"recurrent_a2c"`` or ``"reinforce"``.
        sequence_model: ``"lstm"`` or ``"transformer"``.
        vision: ``"cached"`` (frozen ResNet18 features looked up per pose via
            ``CachedVisionWrapper``, like ``hyperparams/a2c.py``), ``"none"`` (graphs + last
            action only) or ``"finetune"`` (the thesis: ResNet18 trained end to end on the
            224×224 renders; slow on a CPU).
        protocol: ``"thesis"`` (the thesis code's update rules, action head and kitchen
            order) or ``"sb3"`` (SB3-style updates; see the module docstring).
        rho: the thesis reward's step penalty; None: Table 2's value of the agent.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol={protocol!r}: expected one of {PROTOCOLS}")
    thesis = protocol == "thesis"
    if (algo, sequence_model) not in STEP_PENALTY:
        raise ValueError(f"no thesis agent {algo!r} × {sequence_model!r}: expected one of "
                         f"{sorted(STEP_PENALTY)}")
    block: dict[str, Any] = {
        "policy": "SequencePolicy",
        "n_timesteps": THESIS_TIMESTEPS,
        "n_envs": 1,
        **TABLE_8,
        "policy_kwargs": {
            "sequence_model": sequence_model,
            "hidden_dim": 512, "n_layers": 2, "n_heads": 4, "ff_dim": 512, "dropout": 0.1,
            "context_window": 40,
            "trunk_arch": [512, 512],
            # REINFORCE has no critic: its actor-only policy takes only the policy head.
            "net_arch": {"pi": [512], "vf": [512]} if algo == "recurrent_a2c" else {"pi": [512]},
            "features_extractor_kwargs": {"vision": vision},
            **({"joint_action": True} if thesis else {}),
        },
        "env_kwargs": env_kwargs(STEP_PENALTY[(algo, sequence_model)] if rho is None else rho,
                                 max_steps=40,
                                 scene_sampling="fixed" if thesis else "cycle",
                                 observe_rgb=vision == "finetune",
                                 **({"credit_start_view": True} if thesis else {})),
        "callback": METRICS_CALLBACK,
        "monitor_kwargs": MONITOR_KWARGS,
    }
    if vision == "cached":
        block["env_wrapper"] = CACHED_VISION
    if algo == "recurrent_a2c":
        block.update(n_steps=40, gae_lambda=1.0, vf_coef=1.0, ent_coef=0.03)
        if thesis:  # n_steps only sets the log interval then
            block["n_episodes"] = 1
    elif thesis:
        block.update(n_episodes=1, normalize_returns="episode", ent_coef=0.0)
    else:
        block.update(n_episodes=10, ent_coef=0.0)
    if thesis:  # 10,000 episodes; the step budget only caps them (40-step episodes)
        block = with_episode_budget(block, THESIS_EPISODES)
        block["n_timesteps"] = THESIS_EPISODES * 40
    return copy.deepcopy(block)
