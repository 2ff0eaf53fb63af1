"""Thesis chapter 7 in one command: the agents × seeds ablation with its baselines and report.

Usage::

    python -m sb3_essgg.experiments.ablation --preset fast --out results/ablation-fast
    python -m sb3_essgg.experiments.ablation --preset thesis --out OUT --workers 2
    python -m sb3_essgg.experiments.ablation --preset thesis --out OUT --backend ray --address auto
    python -m sb3_essgg.experiments.ablation --preset thesis --out OUT --shard 3/10   # job array

A preset (``sb3_essgg/experiments/presets/<name>.yml``, or a path to such a file) names the
agents, seeds, training steps, visibility rules, vision mode, model/env overrides and the
evaluation. The options ``--agents``, ``--seeds``, ``--timesteps``, ``--episodes``,
``--visibility-update`` and ``--imitation-warm-start ENCODER.pt`` (thesis 6.4.2) replace the
preset's values.

The preset and the replacements are checked against :mod:`.schema` before anything runs
(types, ranges, known agents and splits, no repeated agent or seed, no unknown key). The run
list is every agent × seed × visibility rule (training runs, :mod:`.runs`) plus one set of
shared baselines per seed × visibility rule (:mod:`.baselines`). Each invocation appends its
record to ``OUT/invocations.jsonl`` (:mod:`.invocations`). Every run and table records the hash
of its settings (:mod:`.specs`): rerunning the same command skips what is finished with the
same settings, resumes interrupted runs from their last checkpoint and recomputes evaluation
and baseline tables that are missing, unreadable or stale. A run folder trained with other
settings (e.g. another ``--timesteps``) stops the invocation before any work, naming the folder
and the differing settings; ``--extend`` trains those that differ only by fewer timesteps on
(:mod:`.extend`), ``--replace`` moves such folders to ``OUT/replaced/`` and trains them
again. A run that crashes is reported and the others go on (the exit status is 1 if any
failed). Runs execute in ``--workers`` local processes (one torch thread each), as Ray tasks on
an existing cluster (``--backend ray``), or only the ``--shard i/n`` part of the list; results
land in the same folder whichever way.
At the end (unless ``--no-report``) :mod:`.report` writes ``OUT/report/``.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from importlib import resources
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import yaml
from tqdm import tqdm

from sb3_essgg.arguments import count
from sb3_essgg.envs.graph_state import VISIBILITY_MODES
from sb3_essgg.experiments.baselines import BaselineSpec
from sb3_essgg.experiments.invocations import append_invocation
from sb3_essgg.experiments.progress import POLL_S, StepsBar
from sb3_essgg.experiments.schema import PresetError, validate_preset
from sb3_essgg.experiments.specs import WORKER_THREADS, EvalConfig, RunSpec
from sb3_essgg.experiments.study import preset_agents, with_agent_defaults
from sb3_essgg.scripts import run_command

#: Preset names of earlier versions, with what they are called now (a preset is named after the
#: registry entry it benchmarks).
RENAMED_PRESETS = {"explorer": "explorer_thesis", "explorer_strict_rho003": "explorer_strict",
                   "graph_ablation_a2c_ego": "graph_ablation (its rung graph_a2c_gssg_ego)"}
#: Presets whose runs the current env and thesis blocks no longer make, and where their
#: reports are kept.
RETIRED_PRESETS = {
    name: ("it ran SB3-style updates on the recorded visibility values; its report is "
           f"results/ablation-thesis/archive/{name}/; the thesis protocol is preset 'thesis'")
    for name in ("thesis_10envs", "thesis_1env")} | {
    "a2c_lstm_120k_10envs": ("it ran SB3-style updates on the recorded visibility values; its "
                             "report is results/a2c-lstm-120k/; the thesis protocol is preset "
                             "'thesis'")}


def load_preset(name_or_path: str) -> dict[str, Any]:
    """A preset by name (shipped ``presets/<name>.yml``) or path, checked against
    :mod:`.schema`; errors name the file."""
    path = Path(name_or_path)
    if path.suffix not in (".yml", ".yaml"):
        shipped = resources.files("sb3_essgg.experiments") / "presets" / f"{name_or_path}.yml"
        if not shipped.is_file() and name_or_path in RETIRED_PRESETS:
            raise PresetError(f"preset {name_or_path!r} was retired: "
                              f"{RETIRED_PRESETS[name_or_path]}")
        if not shipped.is_file() and name_or_path in RENAMED_PRESETS:
            raise PresetError(f"preset {name_or_path!r} was renamed: use "
                              f"{RENAMED_PRESETS[name_or_path]!r}")
        if not shipped.is_file():
            names = sorted(p.name[:-4] for p in (resources.files("sb3_essgg.experiments")
                                                / "presets").iterdir() if p.name.endswith(".yml"))
            raise PresetError(f"unknown preset {name_or_path!r}: expected one of {names} or a "
                              ".yml file")
        text, where = shipped.read_text(), f"preset {name_or_path!r}"
    else:
        if not path.is_file():
            raise PresetError(f"preset file {str(path)!r} does not exist")
        text, where = path.read_text(), f"preset file {str(path)!r}"
    try:
        preset = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise PresetError(f"{where} is not valid YAML ({exc})") from exc
    return validate_preset(preset, where)


def plan(preset: dict[str, Any], warm_start: str | None = None
         ) -> tuple[list[RunSpec], list[BaselineSpec]]:
    """The training runs and shared baselines of a preset, in a fixed order."""
    agents = preset_agents(preset, "preset")
    full = with_agent_defaults(preset, agents, "preset")
    ev = full["eval"]
    eval_cfg = EvalConfig(**{**ev, "splits": tuple(ev.get("splits", ("train", "test")))})
    visibility = preset.get("visibility", "thesis")
    steps = full["timesteps"]
    runs = [RunSpec(agent=a, seed=int(s), visibility_update=v,
                    timesteps=int(steps[a] if isinstance(steps, dict) else steps),
                    vision=full["vision"], overrides=dict(preset.get("overrides") or {}),
                    warm_start=warm_start, save_freq=int(preset.get("save_freq", 10_000)),
                    eval=eval_cfg, visibility=visibility, episodes=preset.get("episodes"),
                    arm=agents[a])
            for v in full["visibility_update"] for a in preset["agents"]
            for s in preset["seeds"]]
    baselines = [BaselineSpec(seed=int(s), visibility_update=v, eval=eval_cfg,
                              visibility=visibility)
                 for v in full["visibility_update"] for s in preset["seeds"]]
    return runs, baselines


def shard(items: list[Any], spec: str | None) -> list[Any]:
    """The ``i/n`` part (0-based i) of ``items``: every n-th item from the i-th."""
    if spec is None:
        return items
    try:
        i, n = (int(x) for x in spec.split("/"))
    except ValueError as err:
        raise ValueError(f"--shard {spec!r}: expected i/n with integers, e.g. 0/4") from err
    if not (n >= 1 and 0 <= i < n):
        raise ValueError(f"--shard {spec!r}: expected 0 ≤ i < n")
    return items[i::n]


def _execute(spec: RunSpec | BaselineSpec, out: str, progress_bar: bool = False
             ) -> dict[str, Any]:
    """One run in this process (a worker or a Ray task); failures become a status."""
    import torch

    from sb3_essgg.experiments.baselines import execute_baselines
    from sb3_essgg.experiments.runs import execute

    torch.set_num_threads(WORKER_THREADS)
    try:
        if isinstance(spec, BaselineSpec):
            return execute_baselines(spec, Path(out))
        return execute(spec, Path(out), progress_bar)
    except Exception as exc:  # a crashed run is reported; the others go on
        return {"run": spec.run_id, "status": "failed",
                "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


def _init_worker() -> None:
    os.environ["OMP_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = str(WORKER_THREADS)


def _drain(pending: set[Any], wait_some: Callable[[set[Any]], tuple[Any, Any]],
           result: Callable[[Any], dict[str, Any]], bar: tqdm, steps: StepsBar
           ) -> list[dict[str, Any]]:
    """The results of the ``pending`` tasks of other processes (futures, Ray refs) in the
    order they end: ``wait_some`` returns (done, …) within :data:`POLL_S`; the bar over runs
    moves as each ends, the bar over env steps at every poll."""
    results: list[dict[str, Any]] = []
    pending = set(pending)
    while pending:
        done, _ = wait_some(pending)
        for task in done:
            results.append(result(task))
            pending.discard(task)
            bar.update()
        steps.refresh()
    steps.close()
    return results


def run_all(specs: list[RunSpec | BaselineSpec], out: Path, workers: int = 1,
            backend: str = "local", address: str | None = None) -> list[dict[str, Any]]:
    """Execute ``specs`` (finished ones are skipped inside each run); a bar over runs, and
    with other processes a bar over the env steps their runs have trained
    (:class:`~sb3_essgg.experiments.progress.StepsBar`)."""
    results: list[dict[str, Any]] = []
    bar = tqdm(total=len(specs), desc="runs", unit="run")
    if backend == "ray":
        import ray

        # --address, else RAY_ADDRESS (ray.init reads it too, and then refuses num_cpus);
        # with neither Ray starts a local cluster of --workers CPUs.
        address = address or os.environ.get("RAY_ADDRESS") or None
        ray.init(address=address, num_cpus=None if address else max(1, workers),
                 ignore_reinit_error=True, include_dashboard=False,
                 runtime_env={"env_vars": {"OMP_NUM_THREADS": str(WORKER_THREADS),
                                               "MKL_NUM_THREADS": str(WORKER_THREADS)}})
        task = ray.remote(num_cpus=1)(_execute)
        results = _drain({task.remote(s, str(out)) for s in specs},
                         lambda p: ray.wait(list(p), num_returns=1, timeout=POLL_S), ray.get,
                         bar, StepsBar(specs, out))
    elif workers <= 1:
        for s in specs:
            results.append(_execute(s, str(out), progress_bar=True))
            bar.update()
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn"),
                                 initializer=_init_worker) as pool:
            results = _drain({pool.submit(_execute, s, str(out)) for s in specs},
                             lambda p: wait(p, timeout=POLL_S, return_when=FIRST_COMPLETED),
                             lambda fut: fut.result(), bar, StepsBar(specs, out))
    bar.close()
    return results


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.experiments.ablation",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="fast", help="thesis | fast | smoke | a .yml file")
    p.add_argument("--out", type=Path, required=True, help="results folder")
    p.add_argument("--agents", nargs="+", help="replace the preset's agents")
    p.add_argument("--seeds", nargs="+", type=int, help="replace the preset's seeds")
    p.add_argument("--timesteps", type=int, help="training steps per run")
    p.add_argument("--episodes", type=int,
                   help="training episodes per run (a budget within --timesteps)")
    p.add_argument("--visibility-update", nargs="+", choices=VISIBILITY_MODES)
    p.add_argument("--imitation-warm-start", metavar="ENCODER_PT",
                   help="start every run's extractor from this encoder.pt (thesis 6.4.2)")
    p.add_argument("--workers", type=count, default=1, help="local worker processes")
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--address", help="Ray cluster address (e.g. auto or HOST:6379); default: "
                   "$RAY_ADDRESS, else start a local one")
    p.add_argument("--shard", help="run only part i/n of the run list (job arrays)")
    p.add_argument("--no-report", action="store_true", help="skip the report at the end")
    p.add_argument("--extend", action="store_true",
                   help="train run folders that differ only by fewer timesteps on to "
                        "--timesteps (one more segment) instead of refusing them")
    p.add_argument("--replace", action="store_true",
                   help="move run folders trained with other settings to OUT/replaced/ and "
                        "train them again (default: refuse)")
    return p


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The preset with the command-line replacements, checked like a file."""
    preset = load_preset(args.preset)
    given = [k for k in ("agents", "seeds", "timesteps", "episodes", "visibility_update")
             if getattr(args, k) is not None]
    if not given:
        return preset
    merged = {**preset, **{k: getattr(args, k) for k in given}}
    flags = " ".join(f"--{k.replace('_', '-')}" for k in given)
    return validate_preset(merged, f"preset {args.preset!r} with {flags}")


def refuse_conflicts(runs: list[RunSpec], out: Path, replace: bool,
                     extend: bool = False) -> None:
    """Stop before any work if a run folder holds training with other settings; with
    ``extend``, first train on those that differ only by fewer timesteps (:mod:`.extend`);
    with ``replace``, move the others to ``OUT/replaced/<run_id>-<n>/`` (nothing is
    deleted)."""
    from sb3_essgg.experiments.extend import extend_run, extension_problem
    from sb3_essgg.experiments.runs import trained_conflict

    conflicts = [(r, msg) for r in runs
                 if (msg := trained_conflict(r, out / "runs" / r.run_id))]
    extensible: list[RunSpec] = []
    if extend:
        problems = {r.run_id: extension_problem(r, out / "runs" / r.run_id) for r, _ in conflicts}
        extensible = [r for r, _ in conflicts if problems[r.run_id] is None]
        conflicts = [(r, f"{msg}; --extend: {problems[r.run_id]}")
                     for r, msg in conflicts if problems[r.run_id] is not None]
    if conflicts and not replace:
        lines = "\n".join(f"  {msg}" for _, msg in conflicts)
        raise SystemExit(f"error: {len(conflicts)} run folder(s) of --out {str(out)!r} hold "
                         f"training with other settings than this invocation:\n{lines}\n"
                         "use a fresh --out, or --replace to move them to "
                         f"{str(out / 'replaced')!r} and train them again")
    for run in extensible:  # only once nothing is refused
        old = extend_run(run, out / "runs" / run.run_id)["extended_from"][-1]["timesteps"]
        print(f"extending {out / 'runs' / run.run_id}: {old} → {run.timesteps} timesteps")
    for run, _ in conflicts:
        n = 1
        while (out / "replaced" / f"{run.run_id}-{n}").exists():
            n += 1
        dest = out / "replaced" / f"{run.run_id}-{n}"
        dest.parent.mkdir(parents=True, exist_ok=True)
        (out / "runs" / run.run_id).rename(dest)
        print(f"moved {out / 'runs' / run.run_id} (other settings) to {dest}")


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    args = _parser().parse_args(argv)
    try:
        preset = _settings(args)
    except PresetError as err:
        raise SystemExit(f"error: {err}") from err
    if args.imitation_warm_start and not Path(args.imitation_warm_start).is_file():
        raise SystemExit(f"--imitation-warm-start {args.imitation_warm_start!r}: no such file")
    args.out.mkdir(parents=True, exist_ok=True)
    if not os.access(args.out, os.W_OK):
        raise SystemExit(f"--out {str(args.out)!r} is not writable")
    runs, baselines = plan(preset, args.imitation_warm_start)
    specs = shard([*baselines, *runs], args.shard)
    # Only this shard's folders: shard jobs of one job array never move each other's.
    refuse_conflicts([s for s in specs if isinstance(s, RunSpec)], args.out, args.replace,
                     args.extend)
    append_invocation(args.out, sys.argv[1:] if argv is None else argv, str(args.preset),
                      preset, [*baselines, *runs], args.shard)
    results = run_all(specs, args.out, args.workers, args.backend, args.address)
    failed = [r for r in results if r["status"] == "failed"]
    for r in failed:
        print(f"FAILED {r['run']}: {r['error']}\n{r['traceback']}", file=sys.stderr)
    print(f"{len(results) - len(failed)} of {len(results)} runs finished "
          f"({sum(r['status'] == 'skipped' for r in results)} already done)")
    if not args.no_report and args.shard is None:
        from sb3_essgg.experiments.report import write_report

        write_report(args.out)
    if failed:
        raise SystemExit(1)
    return results


if __name__ == "__main__":
    run_command(main)
