"""zoo config of run reinforce_lstm-every_step-s1 (written by sb3_essgg.experiments)."""

from sb3_essgg.zoo.registry import agent_hyperparams

hyperparams = {'ESSGG-v0': agent_hyperparams(
    'reinforce_lstm', vision='none',
    overrides={'n_envs': 10, 'env_kwargs': {'visibility_update': 'every_step'}, 'monitor_kwargs': {'info_keywords': ('node_recall', 'edge_recall', 'steps', 'path_length', 'move_success_rate')}})}
