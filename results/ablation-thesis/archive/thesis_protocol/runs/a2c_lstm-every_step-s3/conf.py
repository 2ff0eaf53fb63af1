"""zoo config of run a2c_lstm-every_step-s3 (written by sb3_essgg.experiments)."""

from sb3_essgg.callbacks import with_episode_budget
from sb3_essgg.zoo.registry import agent_hyperparams

hyperparams = {'ESSGG-v0': with_episode_budget(agent_hyperparams(
    'a2c_lstm', vision='none',
    overrides={'env_kwargs': {'visibility_update': 'every_step', 'visibility': 'thesis'}, 'monitor_kwargs': {'info_keywords': ('node_recall', 'edge_recall', 'steps', 'path_length', 'move_success_rate')}}), 10000)}
