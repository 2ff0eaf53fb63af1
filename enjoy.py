"""rl-zoo playback entry point for ESSGG-v0: ``python enjoy.py --algo a2c --env ESSGG-v0 -f logs``.

Imports ``sb3_essgg`` (registers ``ESSGG-v0``) and adds this project's algorithms
(``recurrent_a2c``, ``reinforce``) to the zoo before it parses ``--algo``, then runs
``rl_zoo3.enjoy.enjoy`` so every zoo flag works (``--exp-id``, ``--load-best``, ``-n``,
``--deterministic``, ``--no-render`` …). The zoo rebuilds the env from the run's saved
``env_kwargs``; for metrics per scene use ``python -m sb3_essgg.evaluate``.
"""

from __future__ import annotations

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)


def main() -> None:
    from rl_zoo3.enjoy import enjoy

    from sb3_essgg.algos import register_zoo

    register_zoo()
    enjoy()


if __name__ == "__main__":
    main()
