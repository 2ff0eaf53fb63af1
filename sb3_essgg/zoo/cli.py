"""The ``train.py`` / ``enjoy.py`` command lines: rl-zoo3's own, with this project's additions.

``train.py`` (``essgg train``, :func:`sb3_essgg.train.train_main`) keeps every zoo flag and
adds, before ``rl_zoo3.train.train`` parses ``sys.argv``:

* ``--agent NAME``: train the registry entry ``NAME`` (:mod:`sb3_essgg.zoo.registry`), i.e.
  ``--algo`` its algorithm and ``--conf-file`` a config that looks it up, so it works from any
  folder (the configuration ships inside the package);
* without ``--agent`` or ``--conf-file``, the registry's default entry for ``--algo``
  (:data:`~sb3_essgg.zoo.defaults.DEFAULT_AGENT`), so ``python train.py --algo a2c --env
  ESSGG-v0`` trains the shipped A2C;
* the config's ``env_kwargs`` are also given to the zoo's evaluation env (``--eval-freq``,
  ``-optimize``): rl-zoo3 2.9 copies them only when they come from ``--env-kwargs``, and a
  default evaluation env has observations the model cannot read;
* ``-optimize`` runs the thesis's length-calibrated tuning (:mod:`sb3_essgg.tuning`): its flags
  (``--seeds-per-trial``, ``--step-penalty-range``, …) are taken out of ``argv`` here and the
  zoo's ExperimentManager is replaced by :class:`~sb3_essgg.tuning.manager.TuningExperimentManager`
  (the same outside ``-optimize``, except that ``--trial-id`` also restores the trial's ρ);
  ``--help`` lists them after the zoo's flags.

Flags are read with :mod:`argparse` like the zoo reads them, so ``--algo=a2c`` and
``--conf-file=FILE`` work, and a flag without its value is an argparse error.
"""

from __future__ import annotations

import argparse
import runpy
import sys
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from sb3_essgg import ENV_ID
from sb3_essgg.zoo.defaults import DEFAULT_AGENT
from sb3_essgg.zoo.registry import RENAMED, agent_spec, config_file_text


def _parser() -> argparse.ArgumentParser:
    # Only the flags this module reads; everything else passes through to the zoo unchanged.
    p = argparse.ArgumentParser(prog="train.py", add_help=False, allow_abbrev=False)
    p.add_argument("--algo", default="ppo")
    p.add_argument("--env", default=ENV_ID)
    p.add_argument("-conf", "--conf-file", dest="conf_file", default=None)
    p.add_argument("--env-kwargs", dest="env_kwargs", nargs="+", default=None)
    p.add_argument("--eval-env-kwargs", dest="eval_env_kwargs", nargs="+", default=None)
    return p


def parse_known(argv: list[str]) -> argparse.Namespace:
    """The flags of ``argv`` this module needs (``--algo``, ``--env``, ``--conf-file``, …)."""
    args, _ = _parser().parse_known_args(argv)
    return args


def load_config(path: str | Path) -> dict[str, Any]:
    """The ``hyperparams`` dict of a ``.py`` config file (run with :mod:`runpy`, as a module
    would be), or of a ``.yml`` file (read by the zoo itself; returned as {} here)."""
    path = Path(path)
    if not path.is_file():
        renamed = RENAMED.get(path.stem)
        hint = f" (registry entry {path.stem!r} was renamed: use {renamed})" if renamed else ""
        raise FileNotFoundError(f"--conf-file {str(path)!r}: no such file{hint}")
    if path.suffix != ".py":
        return {}
    ns = runpy.run_path(str(path))
    if not isinstance(ns.get("hyperparams"), dict):
        raise ValueError(f"--conf-file {str(path)!r}: expected a module-level dict "
                         "`hyperparams = {env_id: {...}}`")
    return ns["hyperparams"]


def agent_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="train.py", add_help=False, allow_abbrev=False)
    p.add_argument("--agent", default=None, metavar="NAME",
                   help="train the registry entry NAME (sb3_essgg.zoo.registry), from any "
                        "folder; sets --algo and the config")
    return p


#: Torch threads of ``train.py`` / ``enjoy.py`` without ``--num-threads``: the runner's one
#: (acting at one env is hundreds of small ops; more threads only contend on a busy machine).
DEFAULT_THREADS = 1


def with_default_threads(argv: list[str]) -> list[str]:
    """``argv`` with ``--num-threads 1`` unless it gives ``--num-threads`` (``-1``: torch's
    own default)."""
    if any(a == "--num-threads" or a.startswith("--num-threads=") for a in argv):
        return argv
    return [*argv, "--num-threads", str(DEFAULT_THREADS)]


def with_agent_config(argv: list[str], folder: str | Path) -> list[str]:
    """Replace ``--agent NAME`` (or, with neither it nor ``--conf-file``, the registry's
    default entry for ``--algo``) by ``--algo ALGO --conf-file FOLDER/NAME.py``, a config
    file that looks the entry up (``--env ESSGG-v0`` added when absent: the zoo's default is
    CartPole); ``argv`` unchanged when it has a ``--conf-file``.

    :raises ValueError: ``--agent`` beside ``--conf-file``, or beside a different ``--algo``
        or ``--env``.
    """
    agent_args, argv = agent_parser().parse_known_args(argv)
    name, args = agent_args.agent, parse_known(argv)
    given_algo = any(a == "--algo" or a.startswith("--algo=") for a in argv)
    given_env = any(a == "--env" or a.startswith("--env=") for a in argv)
    if name is None:
        if args.conf_file is not None or args.algo not in DEFAULT_AGENT:
            return argv
        name = DEFAULT_AGENT[args.algo]
    elif args.conf_file is not None:
        raise ValueError(f"--agent {name!r} and --conf-file {args.conf_file!r}: give one")
    if given_env and args.env != ENV_ID:
        raise ValueError(f"--env {args.env}: the registry's configs train on {ENV_ID} (an "
                         "explorer adds its ExplorerObservation as the zoo's env_wrapper; "
                         "ESSGG-Explorer-v0 is for loading its checkpoints)")
    spec = agent_spec(name)
    if given_algo and args.algo != spec.algo:
        raise ValueError(f"--agent {name!r} is trained with --algo {spec.algo}, "
                         f"not --algo {args.algo}")
    conf = Path(folder) / f"{name}.py"
    conf.write_text(config_file_text(name))
    return [*([] if given_algo else ["--algo", spec.algo]),
            *([] if given_env else ["--env", ENV_ID]), *argv, "--conf-file", str(conf)]


def config_env_kwargs(argv: list[str]) -> dict[str, Any]:
    """``env_kwargs`` of the ``--conf-file`` in ``argv`` for its ``--env``, or {}."""
    args = parse_known(argv)
    if args.conf_file is None:
        return {}
    block = load_config(args.conf_file).get(args.env, {})
    return dict(block.get("env_kwargs", {}))


def with_eval_env_kwargs(argv: list[str]) -> list[str]:
    """Make the zoo's evaluation env use the config's ``env_kwargs`` (see the module doc)."""
    args = parse_known(argv)
    if args.env_kwargs is not None or args.eval_env_kwargs is not None:
        return argv
    kwargs = config_env_kwargs(argv)
    return [*argv, "--eval-env-kwargs", *(f"{k}:{v!r}" for k, v in kwargs.items())] \
        if kwargs else argv


def enjoy_main(argv: list[str] | None = None) -> None:
    """``python enjoy.py …``: the zoo's playback with this project's algorithms registered,
    printing each finished episode's Node Recall and steps and their means at the end."""
    import rl_zoo3.enjoy as zoo_enjoy

    from sb3_essgg.zoo.registration import register_zoo

    register_zoo(samplers=False)
    sys.argv = [sys.argv[0], *with_default_threads(sys.argv[1:] if argv is None else argv)]
    zoo_make = zoo_enjoy.create_test_env
    zoo_enjoy.create_test_env = lambda *a, **kw: EpisodeMetricsPrinter(zoo_make(*a, **kw))
    try:
        zoo_enjoy.enjoy()
    finally:
        zoo_enjoy.create_test_env = zoo_make


class EpisodeMetricsPrinter(VecEnvWrapper):
    """Prints the env's ``node_recall`` and ``steps`` infos at each episode's end (the zoo's
    enjoy prints only rewards and lengths), and their means on ``close``."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.recalls: list[float] = []
        self.steps: list[int] = []

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        for done, info in zip(dones, infos, strict=True):
            if done and "node_recall" in info:
                self.recalls.append(float(info["node_recall"]))
                self.steps.append(int(info["steps"]))
                print(f"Node Recall {self.recalls[-1]:.3f} in {self.steps[-1]} steps")
        return obs, rewards, dones, infos

    def close(self) -> None:
        if self.recalls:
            print(f"{len(self.recalls)} episodes: mean Node Recall "
                  f"{np.mean(self.recalls):.3f}, mean steps {np.mean(self.steps):.2f}")
        self.venv.close()


def record_video_main(argv: list[str] | None = None) -> None:
    """``python record_video.py …``: the zoo's ``rl_zoo3.record_video`` (which in rl-zoo3 2.9
    has no ``--gym-packages``) with ``ESSGG-v0`` and this project's algorithms registered."""
    import runpy

    from sb3_essgg.zoo.registration import register_zoo

    register_zoo(samplers=False)
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    runpy.run_module("rl_zoo3.record_video", run_name="__main__")
