"""The rl-zoo hyperparameters of the explorers (the ``explorer_*`` entries of
:mod:`sb3_essgg.zoo.registry`).

One function builds every variant so the registry entries differ only in the named switches:
SB3 PPO, :class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation` (egocentric memory map, no
padded graphs), :class:`~sb3_essgg.features.map_encoder.MapEncoder`, and either the recall
reward (:class:`~sb3_essgg.envs.explorer_reward.RecallReward`) or the env's thesis reward.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.arguments import checked
from sb3_essgg.features.map_encoder import MapEncoder
from sb3_essgg.zoo.blocks import METRICS_CALLBACK, MONITOR_KWARGS, env_kwargs

OBS_WRAPPER = "sb3_essgg.envs.explorer_obs.ExplorerObservation"
REWARD_WRAPPER = "sb3_essgg.envs.explorer_reward.RecallReward"
REWARDS = ("recall", "thesis")
#: The env's step penalty (Table 2's A2C-LSTM ρ) where the recall reward replaces its reward.
THESIS_STEP_PENALTY = 0.014
#: PPO's values shared by the map and the graph explorers.
EXPLORER_PPO = {"n_epochs": 4, "learning_rate": 3e-4, "gamma": 0.99, "gae_lambda": 0.95,
                "clip_range": 0.2, "ent_coef": 0.01, "vf_coef": 0.5, "max_grad_norm": 0.5}


def recall_reward(rho: float, beta: float = 0.1) -> dict[str, Any]:
    """The zoo ``env_wrapper`` entry of :class:`RecallReward` with these weights, checked
    here (a finite number ≥ 0 each, not a string: a ValueError naming ``rho`` or ``beta``)
    so a bad config fails when it is built, not when the first env is made. The values are
    kept as given (the config, and so its settings hash, stays as before)."""
    checked("rho", rho, low=0)
    checked("beta", beta, low=0)
    return {REWARD_WRAPPER: {"rho": rho, "beta": beta}}


def check_reward(reward: str) -> None:
    """ValueError unless ``reward`` is one of :data:`REWARDS`."""
    if reward not in REWARDS:
        raise ValueError(f"reward={reward!r}: expected one of {REWARDS}")


def reward_terms(reward: str, rho: float, beta: float = 0.1
                 ) -> tuple[float, list[dict[str, Any]]]:
    """What ``reward`` at per-step cost ρ puts into a block: the env's step penalty and the
    wrapper entries to add. ``"thesis"``: the env's reward with step penalty ρ, no wrapper;
    ``"recall"``: :class:`RecallReward` (ρ, ``beta``), the env's step penalty left at
    :data:`THESIS_STEP_PENALTY` (unused)."""
    check_reward(reward)
    if reward == "thesis":
        return rho, []
    return THESIS_STEP_PENALTY, [recall_reward(rho, beta)]


def explorer_hyperparams(rho: float = 0.003, beta: float = 0.1, reward: str = "recall",
                         augment: bool = False, radius: int = 16, view_depth: int = 6,
                         n_timesteps: int = 600_000, max_steps: int = 40,
                         visibility_update: str = "every_step", n_envs: int = 8,
                         n_steps: int = 256, dagger: dict[str, Any] | None = None,
                         free_space: bool = False) -> dict[str, Any]:
    """``{"ESSGG-v0": {...}}`` for the zoo.

    Args:
        reward / rho: ``"recall"``: :class:`RecallReward` with per-step cost ρ (and
            mean-visibility weight ``beta``), the env's step penalty unused (kept at
            :data:`THESIS_STEP_PENALTY`); ``"thesis"``: the env's reward (eq. 17–19) with step
            penalty ρ.
        augment: train on the 10 training kitchens under the 8 grid symmetries (80 scenes,
            :func:`sb3_essgg.scenes.catalog.augmented_scene_paths`); evaluation still uses the
            original kitchens (``--scenes`` replaces ``scenes``).
        radius / view_depth: map half-size and view-cone depth in cells.
        n_timesteps: the zoo's default training length (``-n`` replaces it).
        max_steps / visibility_update: the env setting (step cap, visibility rule).
        n_envs / n_steps: PPO's rollout, ``n_envs × n_steps`` env steps per update.
        free_space: the map's range-sensor channels (seen free, seen blocked, frontier) and
            the frontier scalar (:class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation`).
        dagger: the DAgger phase and imitation term of the zoo's ``dagger_ppo``
            (:class:`~sb3_essgg.dagger_ppo.DAggerPPO` arguments, e.g. ``dagger_states``);
            None for plain PPO.
    """
    step_penalty, reward_wrappers = reward_terms(reward, rho, beta)
    scenes: Any = "train"
    if augment:
        from sb3_essgg.scenes.catalog import augmented_scene_paths

        scenes = augmented_scene_paths("train")
    obs_kwargs: dict[str, Any] = {"radius": radius, "view_depth": view_depth}
    if free_space:  # only when set: the other agents' settings stay as they are
        obs_kwargs["free_space"] = True
    wrappers: list[Any] = [{OBS_WRAPPER: obs_kwargs}, *reward_wrappers]
    return {"ESSGG-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": n_timesteps,
        "n_envs": n_envs,
        "n_steps": n_steps,
        "batch_size": 256,
        **EXPLORER_PPO,
        "policy_kwargs": {"features_extractor_class": MapEncoder,
                          "net_arch": {"pi": [128], "vf": [128]}},
        "env_kwargs": env_kwargs(step_penalty=step_penalty, max_steps=max_steps,
                                 visibility_update=visibility_update, scenes=scenes),
        "env_wrapper": wrappers,
        "callback": METRICS_CALLBACK,
        "monitor_kwargs": MONITOR_KWARGS,
        **(dagger or {}),
    }}
