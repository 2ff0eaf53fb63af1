!!python/object/apply:collections.OrderedDict
- - - callback
    - - sb3_essgg.callbacks.EpisodeMetricsCallback
      - sb3_essgg.callbacks.EpisodeBudget:
          max_episodes: 10000
      - sb3_essgg.callbacks.EpisodeBudget:
          max_episodes: 10000
  - - ent_coef
    - 0.03
  - - env_kwargs
    - credit_start_view: true
      max_steps: 40
      observe_rgb: false
      scene_sampling: fixed
      scenes: train
      step_penalty: 0.014
      visibility: thesis
      visibility_update: every_step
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
    - 1
  - - n_episodes
    - 1
  - - n_steps
    - 40
  - - n_timesteps
    - 400000
  - - policy
    - SequencePolicy
  - - policy_kwargs
    - context_window: 40
      dropout: 0.1
      features_extractor_kwargs:
        vision: none
      ff_dim: 512
      hidden_dim: 512
      joint_action: true
      n_heads: 4
      n_layers: 2
      net_arch:
        pi:
        - 512
        vf:
        - 512
      sequence_model: lstm
      trunk_arch:
      - 512
      - 512
  - - vf_coef
    - 1.0
