"""Which registry entry each zoo algorithm trains by default, and the check that turns the zoo's
own ``python -m rl_zoo3.train --gym-packages sb3_essgg --algo ALGO --env ESSGG-v0`` (no
``--conf-file``) into a one-line instruction instead of SB3's traceback.

Without ``--conf-file`` the zoo reads its own ``hyperparams/<algo>.yml``, which has no entry for
these envs, so it falls back to its ``default`` block: ``MlpPolicy``, which cannot read the
``Dict`` observation (SB3 raises deep inside the model's construction). The zoo imports the
``--gym-packages`` right after parsing its flags, so ``import sb3_essgg`` can see the command
and stop it first. Standard library only: the package's ``__init__`` imports this module.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

#: The registry entry (:mod:`sb3_essgg.zoo.registry`) ``train.py --algo ALGO`` trains
#: without ``--conf-file``, and the one the zoo's own command is told to use.
DEFAULT_AGENT: dict[str, str] = {"a2c": "a2c", "ppo": "ppo", "ppo_lstm": "ppo_lstm",
                                 "recurrent_a2c": "a2c_lstm", "reinforce": "reinforce_lstm"}


def _zoo_flags(argv: Sequence[str]) -> argparse.Namespace:
    # The three flags as rl_zoo3.train spells them (its parser allows abbreviations too).
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--algo", default="ppo")
    p.add_argument("--env", default="CartPole-v1")
    p.add_argument("-conf", "--conf-file", dest="conf_file", default=None)
    args, _ = p.parse_known_args(list(argv))
    return args


def zoo_command_problem(argv: Sequence[str], env_ids: Sequence[str]) -> str | None:
    """The one-line instruction for a zoo training command ``argv`` on one of ``env_ids``
    without ``--conf-file``; None when the command is fine (or not about these envs)."""
    args = _zoo_flags(argv)
    if args.conf_file is not None or args.env not in env_ids:
        return None
    why = (f"rl_zoo3 has no hyperparameters for {args.env} in its {args.algo}.yml (its "
           "'default' MlpPolicy cannot read the Dict observation)")
    if args.algo not in DEFAULT_AGENT:
        return (f"{why}, and no shipped config trains --algo {args.algo} (they use "
                f"{', '.join(sorted(DEFAULT_AGENT))}): e.g. --algo ppo --env ESSGG-v0 "
                "--conf-file hyperparams/explorer_thesis.py")
    name = DEFAULT_AGENT[args.algo]
    return (f"{why}: add --env ESSGG-v0 --conf-file hyperparams/{name}.py (a checkout's "
            f"shipped configs), or run essgg train --agent {name} from any folder")


def _called_from_zoo_train() -> bool:
    """Whether ``rl_zoo3.train.train`` (``python -m rl_zoo3.train`` or ``rl_zoo3 train``) is on
    the call stack, importing its ``--gym-packages``."""
    frame = sys._getframe(1)
    while frame is not None:
        code = frame.f_code
        if code.co_name == "train" and Path(code.co_filename).parts[-2:] == ("rl_zoo3",
                                                                              "train.py"):
            return True
        frame = frame.f_back
    return False


def check_zoo_train_command(env_ids: Sequence[str]) -> None:
    """Stop the zoo's own training command with :func:`zoo_command_problem`'s line on stderr
    (exit status 1); does nothing outside ``rl_zoo3.train``."""
    if not _called_from_zoo_train():
        return
    problem = zoo_command_problem(sys.argv[1:], env_ids)
    if problem is not None:
        raise SystemExit(f"error: {problem}")
