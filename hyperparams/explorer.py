"""rl-zoo preset ``explorer``: SB3 PPO with a small map CNN, built to explore unseen kitchens.

``python train.py --algo ppo --env ESSGG-v0 --conf-file hyperparams/explorer.py -n 600000 -f
logs --seed 0`` then ``python -m sb3_essgg.evaluate --algo ppo -f logs --exp-id K --scenes test
--episodes 100 --deterministic`` (results/explorer/README.md: run B, selected on the train
kitchens among the ablation presets ``explorer_rho01`` / ``explorer_d4`` / ``explorer_strict`` /
``explorer_thesis_reward``).

* Observation: :class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation` — an egocentric
  9 × 33 × 33 memory map (visited cells, headings looked at, blocked cells, view-cone coverage,
  GSSG objects seen / under-seen at their observed positions) and 22 scalars, built only from
  what the agent observed; the padded graphs are not given to the policy.
* Extractor: :class:`~sb3_essgg.features.map_encoder.MapEncoder` (3 strided convs + MLP,
  ≈ 0.1 M parameters), actor and critic one 128-wide layer each.
* Reward: :class:`~sb3_essgg.envs.explorer_reward.RecallReward` — ΔNode Recall + 0.1 Δ mean V
  − ρ (ρ = 0.005 per step) instead of the thesis's edge-dominated eq. 17–19 (the env's reward
  stays the thesis one; Monitor's episode returns are that one).
* Env: the thesis setting (train kitchens, ``every_step``, 40-step cap, Stop chosen).
"""

from sb3_essgg.zoo.explorer import explorer_hyperparams

hyperparams = explorer_hyperparams(rho=0.005, beta=0.1, reward="recall", augment=False)
