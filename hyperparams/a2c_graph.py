"""A small graph-only SB3 A2C for ESSGG-v0: the README's quick-start agent.

``python train.py --algo a2c --env ESSGG-v0 --conf-file hyperparams/a2c_graph.py -n 6000``.
Like ``a2c.py`` (Table 8 lr / γ / clip, Table 2 ρ 0.014, β_val 1, β_ent 0.03) but without the
image stream (``vision="none"``, no render) and with a 128-wide HGT, so a few thousand steps
train in minutes on two CPU cores.
"""

from sb3_essgg.zoo import MONITOR_KWARGS, SB3_CALLBACKS, TABLE_8, env_kwargs, policy_kwargs

hyperparams = {
    "ESSGG-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": 6000,
        "n_envs": 4,
        "n_steps": 10,
        "gae_lambda": 1.0,
        "vf_coef": 1.0,
        "ent_coef": 0.03,
        **TABLE_8,
        "policy_kwargs": policy_kwargs("none", graph_hidden=128, width=256),
        "env_kwargs": env_kwargs(step_penalty=0.014),
        "callback": SB3_CALLBACKS,
        "monitor_kwargs": MONITOR_KWARGS,
    }
}
