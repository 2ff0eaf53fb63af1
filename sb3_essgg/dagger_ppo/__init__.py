"""DAgger-PPO: PPO whose first steps are DAgger with the oracle expert, then a decaying cloning
term (:class:`~sb3_essgg.dagger_ppo.dagger_ppo.DAggerPPO`), beside
:mod:`~sb3_essgg.recurrent_a2c` and :mod:`~sb3_essgg.reinforce`."""

from sb3_essgg.dagger_ppo.dagger_ppo import DAggerPPO, dummy_envs

__all__ = ["DAggerPPO", "dummy_envs"]
