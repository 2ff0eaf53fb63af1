# Full coverage, one change at a time on the same episodes: DAgger's first 40k steps, a ±6 m map.
# Report: results/explorer/full_ablation/.
description: full coverage, explorer_full vs DAgger vs a larger map, 3 seeds x 200k steps
agents: [explorer_full, explorer_full_dagger, explorer_full_r24]
arms:
  explorer_full_dagger: {base: explorer_dagger, set: {rho: 0.001, n_timesteps: 200000, max_steps: 200}, deterministic: false}
  explorer_full_r24: {base: explorer_full, set: {radius: 24}}
seeds: [0, 1, 2]
save_freq: 50000
eval:
  splits: [train, test, test-d4]
  curve_episodes: 100
