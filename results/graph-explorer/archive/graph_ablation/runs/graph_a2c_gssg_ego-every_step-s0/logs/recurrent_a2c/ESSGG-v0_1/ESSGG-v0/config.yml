!!python/object/apply:collections.OrderedDict
- - - callback
    - sb3_essgg.callbacks.EpisodeMetricsCallback
  - - ent_coef
    - 0.01
  - - env_kwargs
    - max_steps: 40
      observe_rgb: false
      scene_sampling: cycle
      scenes: train
      step_penalty: 0.014
      visibility_update: every_step
  - - env_wrapper
    - sb3_essgg.envs.explorer_reward.RecallReward:
        beta: 0.1
        rho: 0.01
  - - gae_lambda
    - 1.0
  - - gamma
    - 0.99
  - - learning_rate
    - 0.0001
  - - max_grad_norm
    - 0.5
  - - monitor_kwargs
    - info_keywords: !!python/tuple
      - node_recall
      - edge_recall
      - steps
      - path_length
      - move_success_rate
  - - n_envs
    - 8
  - - n_steps
    - 40
  - - n_timesteps
    - 200000
  - - normalize_advantage
    - true
  - - policy
    - SequencePolicy
  - - policy_kwargs
    - context_window: 40
      dropout: 0.1
      features_extractor_kwargs:
        graph_hidden: 64
        graph_layers: 1
        graphs:
        - gssg
        node_frame: egocentric
        vision: none
      ff_dim: 128
      hidden_dim: 128
      n_heads: 4
      n_layers: 1
      net_arch:
        pi:
        - 128
        vf:
        - 128
      sequence_model: lstm
      trunk_arch:
      - 128
  - - vf_coef
    - 1.0
