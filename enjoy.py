"""rl-zoo playback entry point for ESSGG-v0: ``python enjoy.py --algo a2c --env ESSGG-v0 -f logs``.

The zoo's ``enjoy`` with this project's algorithms (``recurrent_a2c``, ``reinforce``) registered;
every zoo flag works (``--exp-id``, ``--load-best``, ``-n``, ``--deterministic``,
``--no-render`` …). For metrics per scene use ``python -m sb3_essgg.evaluate``.
"""

from sb3_essgg.scripts import run_command
from sb3_essgg.zoo.cli import enjoy_main as main

if __name__ == "__main__":
    run_command(main)
