"""rl-zoo training entry point for ESSGG-v0: ``python train.py --algo a2c --env ESSGG-v0 …``.

Every zoo flag works (``-n``, ``--seed``, ``-f logs``, ``--eval-freq``, ``-tb``, ``--progress``,
``-params``, ``-optimize`` …); what this project adds (default ``hyperparams/<algo>.py``, the
config's ``env_kwargs`` for the evaluation env, its algorithms and samplers) is in
:mod:`sb3_essgg.zoo.cli`.
"""

from sb3_essgg.scripts import run_command
from sb3_essgg.train import train_main as main

if __name__ == "__main__":
    run_command(main)
