!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 64
  - - callback
    - - sb3_essgg.callbacks.ActingMemoCallback
      - sb3_essgg.callbacks.EpisodeMetricsCallback
  - - clip_range
    - 0.2
  - - ent_coef
    - 0.01
  - - env_kwargs
    - max_steps: 40
      observe_rgb: false
      scenes: train
      step_penalty: 0.014
      visibility_update: every_step
  - - env_wrapper
    - sb3_essgg.envs.explorer_reward.RecallReward:
        beta: 0.1
        rho: 0.01
  - - gae_lambda
    - 0.95
  - - gamma
    - 0.99
  - - learning_rate
    - 0.0003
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
  - - n_epochs
    - 2
  - - n_steps
    - 64
  - - n_timesteps
    - 200000
  - - policy
    - sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy
  - - policy_kwargs
    - features_extractor_class: !!python/name:sb3_essgg.features.extractor.ESSGGExtractor ''
      features_extractor_kwargs:
        graph_hidden: 64
        graph_layers: 1
        graphs:
        - gssg
        node_frame: egocentric
        vision: none
      lstm_hidden_size: 128
      n_lstm_layers: 1
      net_arch:
        pi:
        - 128
        vf:
        - 128
  - - vf_coef
    - 0.5
