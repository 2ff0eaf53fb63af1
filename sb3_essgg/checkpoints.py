"""Find and load rl-zoo checkpoints (``-f logs`` layout: ``logs/<algo>/ESSGG-v0_<id>/``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from sb3_essgg import ENV_ID
from sb3_essgg.scenes.visibility import visibility_of


def experiment_dir(folder: str | Path, algo: str, exp_id: int = 0) -> Path:
    """``folder/algo/ESSGG-v0_<exp_id>``; ``exp_id=0`` picks the latest experiment."""
    root = Path(folder) / algo
    runs = sorted((int(p.name.rsplit("_", 1)[1]), p) for p in root.glob(f"{ENV_ID}_*")
                  if p.name.rsplit("_", 1)[1].isdigit())
    if not runs:
        raise FileNotFoundError(f"no {ENV_ID}_<id> experiments under {root}")
    if exp_id == 0:
        return runs[-1][1]
    found = dict(runs).get(exp_id)
    if found is None:
        raise FileNotFoundError(f"experiment {exp_id} not found under {root}; have "
                                f"{[i for i, _ in runs]}")
    return found


def checkpoint_path(run: Path, load_best: bool = False) -> Path:
    """The final model (``ESSGG-v0.zip``) or, with ``load_best``, ``best_model.zip``."""
    path = run / ("best_model.zip" if load_best else f"{ENV_ID}.zip")
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist"
                                + (" (train with --eval-freq to get a best model)"
                                   if load_best else ""))
    return path


def training_config(run: Path) -> dict[str, Any]:
    """The hyperparameters the run was trained with (the zoo's ``config.yml``).

    rl-zoo writes this file with Python tags, so it is read with yaml's unsafe loader, as the
    zoo's own enjoy script does: only load runs you trust.
    """
    config = run / ENV_ID / "config.yml"
    if not config.is_file():
        raise FileNotFoundError(f"{config} not found: is {run} an rl-zoo run folder?")
    with open(config) as fh:
        return dict(yaml.load(fh, Loader=yaml.UnsafeLoader))  # noqa: S506


def make_eval_env(config: dict[str, Any], **overrides: Any) -> gym.Env:
    """``ESSGG-v0`` built like the run's training env (``env_kwargs`` and ``env_wrapper``),
    with ``overrides`` (e.g. ``scenes``, ``max_steps``) applied to the env kwargs. A config
    without ``visibility`` predates the thesis default: its env gets the recorded values."""
    from rl_zoo3.utils import get_wrapper_class

    kwargs = dict(config.get("env_kwargs") or {})
    env = gym.make(ENV_ID, **{**kwargs, "visibility": visibility_of(kwargs), **overrides})
    wrapper = get_wrapper_class(config)
    return wrapper(env) if wrapper is not None else env


def make_agent_env(agent: str, vision: str = "none", **overrides: Any) -> gym.Env:
    """``ESSGG-v0`` as registry agent ``agent`` trains on it (its ``env_kwargs`` and wrappers:
    the explorers' map, the graph agents' scalars, …), with ``overrides`` applied to the env
    kwargs: the entry point of ``ESSGG-Agent-v0``, so that every agent's checkpoint loads with
    one registered id, ``PPO.load(path, env=gym.make("ESSGG-Agent-v0", agent=NAME))``."""
    from sb3_essgg.zoo.registry import agent_hyperparams

    return make_eval_env(agent_hyperparams(agent, vision), **overrides)


def space_differences(trained: gym.Space, given: gym.Space) -> list[str]:
    """One short line per difference between a checkpoint's space and an env's (per key of a
    Dict space; Boxes by shape, dtype and bounds range, not their bound arrays); [] if equal."""
    if not (isinstance(trained, gym.spaces.Dict) and isinstance(given, gym.spaces.Dict)):
        return [] if trained == given else [
            f"  checkpoint {describe_space(trained)}, env {describe_space(given)}"]
    problems = []
    for key in sorted(set(trained.spaces) | set(given.spaces)):
        a, b = trained.spaces.get(key), given.spaces.get(key)
        if a is None or b is None:
            problems.append(f"  {key!r} only in the {'env' if a is None else 'checkpoint'}")
        elif a != b:
            problems.append(f"  {key!r}: checkpoint {describe_space(a)}, "
                            f"env {describe_space(b)}")
    return problems


#: What makes two ESSGG-v0 observation spaces differ.
_OBSERVATION_CAUSES = ("capacities max_nodes/max_edges, image_size, observe_rgb or the vision "
                       "wrapper")


def _first_lines(lines: list[str], n: int = 8) -> str:
    return "\n".join(lines[:n] + ([f"  … and {len(lines) - n} more"] if len(lines) > n else []))


def check_compatible(model: Any, env: gym.Env, config: dict[str, Any],
                     allow_visibility_change: bool = False,
                     source: str | Path | None = None) -> None:
    """Refuse an env whose observations the checkpoint (file ``source``, named in the
    message) cannot read, or (unless allowed) whose ``visibility_update`` or ``visibility``
    differs from training; the message says what differs."""
    where = "checkpoint" if source is None else f"checkpoint {str(source)!r}"
    problems = space_differences(model.observation_space, env.observation_space)
    if problems:
        raise ValueError(f"{where} and env observations differ ({_OBSERVATION_CAUSES}):\n"
                         + _first_lines(problems))
    env_kwargs = config.get("env_kwargs") or {}
    mode = env_kwargs.get("visibility_update", "every_step")
    now = env.unwrapped.visibility_update
    if mode != now and not allow_visibility_change:
        raise ValueError(f"{where} was trained with visibility_update={mode!r}, env uses "
                         f"{now!r}; pass --allow-visibility-change to evaluate it anyway")
    params = visibility_of(env_kwargs)
    if params != env.unwrapped.visibility and not allow_visibility_change:
        raise ValueError(f"{where} was trained with visibility={params!r} (eq. 13–14 "
                         f"parameters), env uses {env.unwrapped.visibility!r}; build the env "
                         f"with visibility={params!r} (make_eval_env does, from the run's "
                         "config) or pass --allow-visibility-change to evaluate it anyway")


def describe_space(space: gym.Space) -> str:
    """A short description of an observation space (a Box's shape, dtype and bounds range,
    not its bound arrays)."""
    if isinstance(space, gym.spaces.Box):
        return (f"Box{space.shape} {space.dtype} in [{space.low.min():g}, "
                f"{space.high.max():g}]")
    if isinstance(space, gym.spaces.Discrete):
        return f"Discrete({space.n})"
    text = repr(space)
    return text if len(text) <= 80 else f"{text[:77]}..."


def load_model(algo: str, folder: str | Path, exp_id: int = 0, load_best: bool = False,
               device: str = "cpu") -> tuple[Any, dict[str, Any], Path]:
    """(model, training hyperparameters, checkpoint path) of a zoo run."""
    from rl_zoo3 import ALGOS

    from sb3_essgg.zoo import register_zoo

    register_zoo()
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}: expected one of {sorted(ALGOS)}")
    run = experiment_dir(folder, algo, exp_id)
    path = checkpoint_path(run, load_best)
    return (load_checkpoint(ALGOS[algo], path, device=device), training_config(run), path)


def load_algo_checkpoint(algo: str, path: str | Path, device: str = "cpu") -> Any:
    """:func:`load_checkpoint` with the class of zoo algorithm ``algo`` (rl-zoo3's or this
    project's, :func:`~sb3_essgg.zoo.register_zoo`)."""
    from rl_zoo3 import ALGOS

    from sb3_essgg.zoo import register_zoo

    register_zoo(samplers=False)
    return load_checkpoint(ALGOS[algo], path, device=device)


def load_checkpoint(algo_class: Any, path: str | Path, device: str = "cpu",
                    env: gym.Env | Any | None = None) -> Any:
    """``algo_class.load(path, env=env)`` after checking the zip, without re-reading an
    imitation ``pretrained_encoder``.

    The zip must be whole (every member passes its CRC-32 check) and hold an SB3 ``data``
    member saved by ``algo_class`` (:func:`check_saved_class`); ``env`` (optional, a Gym env or
    VecEnv) must have the saved observation and action spaces; the saved weights must fit the
    policy rebuilt from the saved ``policy_kwargs`` (not so after architecture changes of the
    code). Else a ValueError names the file and what differs (spaces by key, weights by
    parameter name and shape) in a few lines.

    A model warm-started with ``ESSGGExtractor(pretrained_encoder=FILE)`` keeps FILE in its
    saved ``policy_kwargs``; SB3 would rebuild the extractor from it (and fail once FILE has
    moved) only for the saved weights to overwrite it. The kwarg is dropped for loading.
    """
    import zipfile
    import zlib

    from stable_baselines3.common.save_util import json_to_data

    where = f"checkpoint {str(path)!r}"
    try:
        with zipfile.ZipFile(path) as zf:
            damaged = zf.testzip()  # reads every member and checks its CRC-32
            if damaged is not None:
                raise ValueError(f"{where} is corrupt: member {damaged!r} fails its CRC-32 "
                                 "check (damaged after it was written; restore or retrain it)")
            data = json_to_data(zf.read("data").decode())
    except zipfile.BadZipFile as err:
        raise ValueError(f"{where} is not a readable zip file ({err}): truncated, or not an "
                         "SB3 model") from err
    except (zlib.error, EOFError) as err:
        raise ValueError(f"{where} is corrupt: a member does not decompress ({err})") from err
    except KeyError as err:
        raise ValueError(f"{where} has no 'data' member: truncated, or not an SB3 model zip"
                         ) from err
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{where} cannot be read: {err}") from err
    check_saved_class(algo_class, data, where)
    custom: dict[str, Any] = {}
    kwargs = data.get("policy_kwargs") or {}
    fe_kwargs = kwargs.get("features_extractor_kwargs") or {}
    if fe_kwargs.get("pretrained_encoder"):
        custom["policy_kwargs"] = {**kwargs, "features_extractor_kwargs": {
            **fe_kwargs, "pretrained_encoder": None}}
    if env is not None:
        env = algo_class._wrap_env(env, data.get("verbose", 0))  # as load does before it checks
        for what in ("observation", "action"):
            problems = space_differences(data[f"{what}_space"], getattr(env, f"{what}_space"))
            if problems:
                why = f" ({_OBSERVATION_CAUSES})" if what == "observation" else ""
                raise ValueError(f"{where} and env {what} spaces differ{why}:\n"
                                 + _first_lines(problems))
    try:
        return algo_class.load(path, env=env, device=device, custom_objects=custom)
    except RuntimeError:
        problems = weight_differences(path, {**data, **custom})
        if not problems:
            raise
        # from None: torch's message lists every parameter, the lines here say it shortly
        raise ValueError(f"{where}: its weights do not fit the policy built from its saved "
                         "policy_kwargs (saved by another version of the code?); load it with "
                         "that version or retrain:\n" + _first_lines(problems)) from None


def weight_differences(path: str | Path, data: dict[str, Any]) -> list[str]:
    """One line per policy parameter whose saved shape (zip ``path``) differs from the
    policy that ``data`` (the zip's deserialised ``data``) builds, or that only one has."""
    import torch
    from stable_baselines3.common.save_util import load_from_zip_file

    _, params, _ = load_from_zip_file(path, device="cpu", print_system_info=False)
    policy = data["policy_class"](data["observation_space"], data["action_space"],
                                  lambda _: 0.0, **(data.get("policy_kwargs") or {}))
    shapes = {k: tuple(v.shape) for k, v in policy.state_dict().items()
              if isinstance(v, torch.Tensor)}
    saved = {k: tuple(v.shape) for k, v in (params or {}).get("policy", {}).items()}
    lines = [f"  {k!r}: {saved[k]} in the file, {shapes[k]} in the policy"
             for k in shapes if k in saved and saved[k] != shapes[k]]
    lines += [f"  {k!r} only in the policy" for k in shapes if k not in saved]
    lines += [f"  {k!r} only in the file" for k in saved if k not in shapes]
    return lines


def _saved_attributes(algo_class: Any, policy: Any) -> set[str] | None:
    """Attribute names an ``algo_class`` model saves in its zip's ``data`` (those its
    constructor sets, as in ``algo_class.load``), or None if it cannot be built that way."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = algo_class(policy=policy, env=None, _init_setup_model=False)
    except Exception:  # noqa: BLE001  (a class that needs more to be built is no candidate)
        return None
    return set(vars(model)) - set(model._excluded_save_params())


def _policy_distance(algo_class: Any, policy: type) -> float:
    """How far up ``policy``'s MRO the nearest of ``algo_class``'s policy aliases is (0: one
    of them exactly; inf: none)."""
    mro = policy.__mro__
    return min((mro.index(a) for a in algo_class.policy_aliases.values() if a in mro),
               default=math.inf)


def check_saved_class(algo_class: Any, data: dict[str, Any], where: str) -> None:
    """Refuse ``data`` (a zip's deserialised ``data`` member) that another algorithm saved.

    SB3 zips do not name their algorithm, but ``data`` holds the model's attributes, each
    algorithm sets its own (PPO: ``clip_range``, ``n_epochs``, …), and the policy class is
    one of its algorithm's policies. The data must hold every attribute ``algo_class`` sets,
    and no other registered algorithm (rl-zoo's and sb3_essgg's) whose attributes it holds may
    explain it better: more of its attributes, or the same with a nearer policy class. A
    ValueError names the algorithm that saved it.
    """
    from rl_zoo3 import ALGOS

    from sb3_essgg.zoo import ZOO_ALGOS

    policy = data.get("policy_class")
    wanted = _saved_attributes(algo_class, policy) if isinstance(policy, type) else None
    if wanted is None:
        return  # nothing to compare with
    keys = set(data)

    def score(cls: Any, attrs: set[str]) -> tuple[int, float]:
        return len(attrs), -_policy_distance(cls, policy)

    fits: dict[Any, tuple[str, set[str]]] = {}
    for name, cls in {**ALGOS, **ZOO_ALGOS}.items():
        attrs = wanted if cls is algo_class else _saved_attributes(cls, policy)
        if attrs is not None and attrs <= keys:
            fits.setdefault(cls, (name, attrs))
    missing = sorted(wanted - keys)
    saver = max(fits, key=lambda c: score(c, fits[c][1]), default=None)
    if not missing and (saver is None or score(saver, fits[saver][1])
                        <= score(algo_class, wanted)):
        return
    if missing:
        why = f"its data lacks {missing}"
    elif fits[saver][1] != wanted:
        why = (f"its data has {sorted(fits[saver][1] - wanted)}, which "
               f"{algo_class.__name__} does not set")
    else:
        why = f"its policy {policy.__name__} is not one of {algo_class.__name__}'s"
    hint = f"; it was saved by {saver.__name__} (--algo {fits[saver][0]})" if saver else ""
    raise ValueError(f"{where} was not saved by {algo_class.__name__}: {why}{hint}")
