"""Expert demonstrations for imitation pretraining (thesis 6.4.1: 10 trajectories × 10 scenes).

Usage::

    python -m sb3_essgg.expert.generate --scenes train --per-scene 10 --out data/demos \
        [--seed 0] [--max-steps 40] [--resume] [--rgb] [--image-size 224] \
        [--visibility-update every_step]

One compressed ``{scene}_{index:03d}.npz`` per trajectory (format :data:`FORMAT_VERSION`), ``T``
steps:

=====================  ==================  ==================================================
field                  dtype, shape        content
=====================  ==================  ==================================================
``obs/<key>``          (T, …) per key      every observation key of the env, stacked: row t
                                           is the observation the expert acted on at step t
``actions``            int64 (T, 2)        the ``(move, rotate)`` it took on that observation
``rewards``            float32 (T,)        reward of step t
``node_recall``        float64 (T + 1,)    Node Recall after 0 … T steps
``terminated``         bool ()             ended by Stop (else truncated at ``max_steps``)
``scene``              str ()              scene name
``index``, ``seed``    int64 ()            trajectory index in its scene; reset / expert seed
``start_pose``         float64 (3,)        x, z (m), heading (°) of the reset pose
``env_kwargs``         str ()              JSON of the env keyword arguments for a replay
                                           (``scenes`` = this file's scene only: its name,
                                           or the absolute path of a non-shipped file)
``format_version``     int64 ()            :data:`FORMAT_VERSION`
=====================  ==================  ==================================================

So ``(obs[t], actions[t])`` is an aligned (input, label) pair (the thesis code was off by one);
``actions[-1]`` is Stop when ``terminated``. Graph-only observations by default; ``--rgb``
adds the ``rgb`` images. Files are written atomically (temporary file, then ``os.replace``);
``--resume`` keeps every file that loads, validates (fields, shapes, dtypes and values: no NaN
reward, node types and slots as the env observes) and matches the requested settings, and
regenerates the rest. Each trajectory's seed derives from ``(--seed, scene, index)``, so a
resumed run writes the same files as an uninterrupted one.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import zlib
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from tqdm import tqdm

from sb3_essgg import ENV_ID  # importing sb3_essgg registers ESSGG-v0
from sb3_essgg.envs.graph_state import VISIBILITY_MODES
from sb3_essgg.expert.expert import ExpertAgent
from sb3_essgg.io import NpzSchema, atomic_savez
from sb3_essgg.scenes.catalog import resolve_scenes, scene_spec
from sb3_essgg.scripts import run_command

FORMAT_VERSION = 1
OBS_PREFIX = "obs/"
# field -> (dtype kinds, ndim); obs/* fields are checked separately.
_FIELDS: dict[str, tuple[str, int]] = {
    "format_version": ("i", 0),
    "scene": ("U", 0),
    "index": ("i", 0),
    "seed": ("iu", 0),
    "start_pose": ("f", 1),
    "env_kwargs": ("U", 0),
    "actions": ("i", 2),
    "rewards": ("f", 1),
    "node_recall": ("f", 1),
    "terminated": ("b", 0),
}
_REQUIRED_OBS = ("pose", "last_action")


class DemoFormatError(ValueError):
    """A demonstration file is missing, truncated, corrupt or inconsistent."""


DEMO_SCHEMA = NpzSchema("demo file", FORMAT_VERSION, _FIELDS, DemoFormatError,
                        regenerate="regenerate with python -m sb3_essgg.expert.generate",
                        finite=("start_pose", "rewards", "node_recall"))


def trajectory_seed(seed: int, scene: str, index: int) -> int:
    """Seed of trajectory ``index`` of ``scene`` (reset pose and expert RNG), from ``seed``."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(scene.encode()), int(index)])
    return int(ss.generate_state(1, np.uint32)[0])


def demo_path(out: Path, scene: str, index: int) -> Path:
    return Path(out) / f"{scene}_{index:03d}.npz"


def record_trajectory(env: gym.Env, scene: str, seed: int) -> dict[str, Any]:
    """One expert episode in ``scene`` from the pose ``env.reset(seed=seed)`` draws.

    Returns the arrays of one file (see the module docstring), without ``index`` and
    ``env_kwargs``.
    """
    obs, info = env.reset(seed=seed, options={"scene": scene})
    start_pose = np.array(info["pose"], dtype=np.float64)
    agent = ExpertAgent(env, seed=seed)
    observations: list[dict[str, np.ndarray]] = []
    actions, rewards, recalls = [], [], [info["node_recall"]]
    done, terminated = False, False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        observations.append(obs)  # the input of step t is what the expert acted on
        actions.append(np.asarray(action, dtype=np.int64))
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        recalls.append(info["node_recall"])
        done = terminated or truncated
    out: dict[str, Any] = {
        f"{OBS_PREFIX}{k}": np.stack([np.asarray(o[k]) for o in observations])
        for k in observations[0]
    }
    out.update(actions=np.stack(actions), rewards=np.asarray(rewards, dtype=np.float32),
               node_recall=np.asarray(recalls, dtype=np.float64),
               terminated=np.array(bool(terminated)), scene=np.array(scene),
               seed=np.array(seed, dtype=np.int64), start_pose=start_pose,
               format_version=np.array(FORMAT_VERSION, dtype=np.int64))
    return out


def save_demo(path: Path, arrays: dict[str, Any]) -> Path:
    """Write one trajectory atomically (:func:`sb3_essgg.io.atomic_savez`)."""
    return atomic_savez(path, arrays)


def load_demo(path: str | os.PathLike) -> dict[str, Any]:
    """Load and validate one trajectory file; errors name the file and the field.

    Returns ``{"obs": {key: (T, …)}, "actions": (T, 2), "rewards", "node_recall",
    "terminated": bool, "scene": str, "index": int, "seed": int, "start_pose": (3,),
    "env_kwargs": dict, "path": str}``.
    """
    path = Path(path)
    where = f"demo file {str(path)!r}"
    arrays = DEMO_SCHEMA.load(path)
    actions = arrays["actions"]
    t = actions.shape[0]
    if t < 1 or actions.shape[1] != 2:
        raise DemoFormatError(f"{where}: field 'actions' has shape {actions.shape}, expected "
                              "(T, 2) with T ≥ 1")
    if not (np.all((actions[:, 0] >= 0) & (actions[:, 0] < 5))
            and np.all((actions[:, 1] >= 0) & (actions[:, 1] < 3))):
        raise DemoFormatError(f"{where}: field 'actions' has values outside MultiDiscrete([5, 3])")
    for key, n in (("rewards", t), ("node_recall", t + 1), ("start_pose", 3)):
        if arrays[key].shape != (n,):
            raise DemoFormatError(f"{where}: field {key!r} has shape {arrays[key].shape}, "
                                  f"expected ({n},)")
    obs = {k[len(OBS_PREFIX):]: v for k, v in arrays.items() if k.startswith(OBS_PREFIX)}
    for key in _REQUIRED_OBS:
        if key not in obs:
            raise DemoFormatError(f"{where}: missing field {OBS_PREFIX + key!r}")
    for key, v in obs.items():
        if v.ndim < 1 or v.shape[0] != t:
            raise DemoFormatError(f"{where}: field {OBS_PREFIX + key!r} has shape {v.shape}, "
                                  f"expected {t} observations (one per action) first")
    try:
        env_kwargs = json.loads(str(arrays["env_kwargs"]))
    except json.JSONDecodeError as exc:
        raise DemoFormatError(f"{where}: field 'env_kwargs' is not JSON ({exc})") from exc
    if not isinstance(env_kwargs, dict):
        raise DemoFormatError(f"{where}: field 'env_kwargs' is {env_kwargs!r}, expected a JSON "
                              "object of env keyword arguments")
    return {"obs": obs, "actions": actions, "rewards": arrays["rewards"],
            "node_recall": arrays["node_recall"], "terminated": bool(arrays["terminated"]),
            "scene": str(arrays["scene"]), "index": int(arrays["index"]),
            "seed": int(arrays["seed"]), "start_pose": arrays["start_pose"],
            "env_kwargs": env_kwargs, "path": str(path), "sha256": file_sha256(path)}


def file_sha256(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes (what ``pretrain --resume`` compares)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _bounds(space: spaces.Space) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of a Box or Discrete observation space, broadcastable to its shape."""
    if isinstance(space, spaces.Discrete):
        return np.asarray(space.start), np.asarray(space.start + space.n - 1)
    return space.low, space.high


def check_against_env(demo: dict[str, Any], scene_names: list[str],
                      observation_space: spaces.Dict) -> None:
    """Raise :class:`DemoFormatError` naming the file and field unless the demo's scene is one
    of its env's and every ``obs/<key>`` has that env's keys, shapes, dtypes and value ranges
    (node slots ``max_nodes``, node types in ``OBJECT_TYPES``, finite features, …)."""
    where = f"demo file {demo['path']!r}"
    if demo["scene"] not in scene_names:
        raise DemoFormatError(f"{where}: field 'scene' is {demo['scene']!r}, expected one of the "
                              f"scenes of its env_kwargs {scene_names}")
    obs, t = demo["obs"], len(demo["actions"])
    missing = sorted(set(observation_space.spaces) - set(obs))
    if missing:
        raise DemoFormatError(f"{where}: missing fields {[OBS_PREFIX + k for k in missing]} "
                              "that its env_kwargs' env observes")
    for key, v in obs.items():
        field_name = f"{OBS_PREFIX}{key}"
        space = observation_space.spaces.get(key)
        if space is None:
            raise DemoFormatError(f"{where}: field {field_name!r} is not an observation of its "
                                  f"env_kwargs' env (keys {sorted(observation_space.spaces)})")
        if v.shape[1:] != space.shape or v.dtype != space.dtype:
            raise DemoFormatError(
                f"{where}: field {field_name!r} has shape {v.shape} and dtype {v.dtype}, "
                f"expected {(t, *space.shape)} {space.dtype} as its env_kwargs' env observes "
                "(max_nodes/max_edges/image_size)")
        low, high = _bounds(space)
        bad = ~((v >= low) & (v <= high))  # NaN compares False: counted as outside too
        if bad.any():
            lo, hi = (np.broadcast_to(b, v.shape)[bad][0].item() for b in (low, high))
            raise DemoFormatError(f"{where}: field {field_name!r} holds {int(bad.sum())} values "
                                  f"outside its observation space, e.g. {v[bad][0].item()!r} where "
                                  f"[{lo}, {hi}] was expected")


def load_demos(directory: str | os.PathLike) -> list[dict[str, Any]]:
    """Every ``*.npz`` trajectory in a folder (sorted by name), validated by :func:`load_demo`
    and against the env its ``env_kwargs`` build (:func:`check_against_env`)."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"demo folder {str(directory)!r} does not exist")
    files = sorted(p for p in directory.glob("*.npz") if not p.name.startswith("."))
    if not files:
        raise DemoFormatError(f"demo folder {str(directory)!r} holds no .npz trajectories; "
                              "create them with python -m sb3_essgg.expert.generate")
    demos = [load_demo(p) for p in files]
    envs: dict[str, tuple[list[str], spaces.Dict]] = {}
    for demo in demos:
        key = json.dumps(demo["env_kwargs"], sort_keys=True)
        if key not in envs:
            from sb3_essgg.envs.essgg_env import ESSGGEnv

            try:
                env = ESSGGEnv(**demo["env_kwargs"])
            except (TypeError, ValueError) as exc:
                raise DemoFormatError(f"demo file {demo['path']!r}: field 'env_kwargs' does not "
                                      f"build the env it was recorded in: {exc}") from exc
            envs[key] = ([s.name for s in env.scenes], env.observation_space)
        check_against_env(demo, *envs[key])
    return demos


def _matches(path: Path, scene: str, index: int, seed: int, env_kwargs: dict,
             observation_space: spaces.Dict) -> bool:
    """Is the file at ``path`` a valid trajectory (values checked, not only fields present)
    for exactly these settings?"""
    try:
        demo = load_demo(path)
        check_against_env(demo, [scene], observation_space)
    except DemoFormatError:
        return False
    return (demo["scene"] == scene and demo["index"] == index and demo["seed"] == seed
            and demo["env_kwargs"] == env_kwargs)


def generate(scenes: Any = "train", per_scene: int = 10, out: str | os.PathLike = "data/demos",
             seed: int = 0, max_steps: int = 40, resume: bool = False, rgb: bool = False,
             image_size: int = 224, visibility_update: str = "every_step",
             progress: bool = True) -> dict[str, Any]:
    """Write ``per_scene`` expert trajectories per scene to ``out``; returns a summary
    (``written``, ``skipped``, ``files``, ``mean_steps``, ``mean_final_recall``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # Shipped kitchens by name, other scene files by absolute path (what an env reloads).
    specs = {s.name: scene_spec(s) for s in resolve_scenes(scenes)}
    names = list(specs)
    env_kwargs = {"scenes": list(specs.values()), "max_steps": int(max_steps),
                  "observe_rgb": bool(rgb), "image_size": int(image_size),
                  "visibility_update": visibility_update}
    env = gym.make(ENV_ID, **env_kwargs)
    written = skipped = 0
    files, steps, recalls = [], [], []
    jobs = [(name, i) for name in names for i in range(int(per_scene))]
    bar = tqdm(jobs, desc="demos", unit="traj", disable=not progress)
    for name, i in bar:
        path = demo_path(out, name, i)
        tseed = trajectory_seed(seed, name, i)
        # The episode depends on its own scene only: record that one (a later run with
        # another scene list then still finds, and keeps, this file).
        file_kwargs = {**env_kwargs, "scenes": [specs[name]]}
        files.append(str(path))
        if resume and _matches(path, name, i, tseed, file_kwargs,
                               env.unwrapped.observation_space):
            skipped += 1
            bar.set_postfix(skipped=skipped)
            continue
        arrays = record_trajectory(env, name, tseed)
        arrays["index"] = np.array(i, dtype=np.int64)
        arrays["env_kwargs"] = np.array(json.dumps(file_kwargs, sort_keys=True))
        save_demo(path, arrays)
        written += 1
        steps.append(len(arrays["actions"]))
        recalls.append(float(arrays["node_recall"][-1]))
    env.close()
    return {"written": written, "skipped": skipped, "files": files,
            "mean_steps": float(np.mean(steps)) if steps else None,
            "mean_final_recall": float(np.mean(recalls)) if recalls else None}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description="Generate expert demonstrations (npz).")
    parser.add_argument("--scenes", nargs="+", default=["train"],
                        help="split name(s) (train/test/all), scene names or .scene.npz paths")
    parser.add_argument("--per-scene", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("data/demos"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=40)
    parser.add_argument("--resume", action="store_true",
                        help="keep valid files already written with the same settings")
    parser.add_argument("--rgb", action="store_true", help="also store the rgb images")
    parser.add_argument("--image-size", type=int, default=224)
    parser.add_argument("--visibility-update", choices=VISIBILITY_MODES, default="every_step")
    args = parser.parse_args(argv)
    for flag, value, least in (("--per-scene", args.per_scene, 1), ("--seed", args.seed, 0),
                               ("--max-steps", args.max_steps, 1),
                               ("--image-size", args.image_size, 1)):
        if value < least:
            parser.error(f"{flag} {value}: expected an integer ≥ {least}")
    summary = generate(args.scenes[0] if len(args.scenes) == 1 else args.scenes,
                       args.per_scene, args.out, args.seed, args.max_steps, args.resume,
                       args.rgb, args.image_size, args.visibility_update)
    line = f"{args.out}: {summary['written']} written, {summary['skipped']} kept"
    if summary["written"]:
        line += (f"; new ones: mean {summary['mean_steps']:.1f} steps, final Node Recall "
                 f"{summary['mean_final_recall']:.3f}")
    print(line)
    return summary


if __name__ == "__main__":
    run_command(main)
