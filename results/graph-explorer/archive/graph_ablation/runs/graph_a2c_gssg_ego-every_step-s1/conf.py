"""zoo config of run graph_a2c_gssg_ego-every_step-s1 (written by sb3_essgg.experiments)."""

from sb3_essgg.zoo.registry import agent_hyperparams

hyperparams = {'ESSGG-v0': agent_hyperparams(
    'graph_a2c_gssg_ego', vision='none',
    overrides={'env_kwargs': {'visibility_update': 'every_step'}, 'monitor_kwargs': {'info_keywords': ('node_recall', 'edge_recall', 'steps', 'path_length', 'move_success_rate')}})}
