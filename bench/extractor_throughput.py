"""ESSGGExtractor speed per vision mode and batch size; prints JSON.

    python bench/extractor_throughput.py [--batches 1 40 400] [--threads 2] [--repeats 3]
        [--modes finetune frozen cached none] [--graph-layers 2] [--acting-graph 4 10]
        [--compile] [--no-dedupe]

For each vision mode (``finetune``, ``frozen``, ``cached``, ``none``) and batch size: samples/s
of the forward pass (no grad) and of forward + backward (training), on real ``ESSGG-v0``
observations (224×224 renders of random-walk poses on the training kitchens). ``cached`` reads
the 512-d frozen ResNet18 features instead of the image (see ``vision_cache.py``);
``cached_speedup_vs_frozen`` is the ratio of their forward samples/s, i.e. what precomputing
the backbone saves per step.

Every batch also gets ``ops_forward`` / ``ops_forward_backward``: the number of aten operators
dispatched by one call (counted with a ``TorchDispatchMode``; views included), with the
``top_ops`` of the forward. Unlike the timings they do not depend on the machine's load, and at
small batches (acting) the time per step is roughly proportional to them — the number to bring
down.

``--compile`` times ``torch.compile(model, dynamic=True)`` (inductor) instead of the eager model
and adds ``compile_s``, the first batch-1 call's time (compilation); ``--no-dedupe`` turns the
graph encoders' equal-node classes off (``GraphEncoder.dedupe``), the per-node computation.
The extractor is built without its acting memo (``acting_memo=False``): the timings repeat one
batch, which the memo would serve from memory; ``bench/train_throughput.py`` measures the memo
on real rollouts (``--no-acting-memo`` to compare).

``--acting-graph B ...`` compares, per acting batch B (= envs), the two ways an on-policy update
can get its features for the largest batch's steps, in ms per step: ``re_encode`` (acting
forward passes of B steps without grad, then one forward + backward of the whole batch — what
the project's algorithms do) and ``keep_acting_graph`` (acting forward passes with grad whose
graphs the update backpropagates through, no second forward).
"""

from __future__ import annotations

import argparse
import collections
import json
import time
import warnings

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import preprocess_obs
from torch.utils._python_dispatch import TorchDispatchMode

import sb3_essgg
from sb3_essgg.features import ESSGGExtractor


def _observations(n: int, seed: int = 0) -> tuple[spaces.Dict, dict[str, np.ndarray]]:
    env = gym.make("ESSGG-v0", scenes="train", observe_rgb=True)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = []
    while len(out) < n:
        out.append(obs)
        obs, _, term, trunc, _ = env.step(np.array([rng.integers(1, 5), rng.integers(0, 3)]))
        if term or trunc:
            obs, _ = env.reset()
    stacked = {k: np.stack([o[k] for o in out]) for k in out[0]}
    stacked["rgb_features"] = rng.standard_normal((n, 512)).astype(np.float32)
    space = dict(env.observation_space.spaces)
    space["rgb_features"] = spaces.Box(-np.inf, np.inf, (512,), np.float32)
    return spaces.Dict(space), stacked


def _time(fn, repeats: int) -> float:
    fn()  # warm-up (allocations, first-call overheads)
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats


class _OpCounter(TorchDispatchMode):
    """Counts the aten operators dispatched while it is active, by name."""

    def __init__(self) -> None:
        super().__init__()
        self.counts: collections.Counter[str] = collections.Counter()

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        self.counts[str(func.overloadpacket)] += 1
        return func(*args, **(kwargs or {}))


def _op_counts(fn) -> collections.Counter[str]:
    with _OpCounter() as counter:
        fn()
    return counter.counts


def _acting_graph(model: ESSGGExtractor, batch: dict[str, torch.Tensor], envs: int,
                  repeats: int) -> dict[str, float]:
    """ms per step of re-encoding vs keeping the acting graphs (see the module docstring)."""
    n = next(iter(batch.values())).shape[0]
    steps = [{k: v[i:i + envs] for k, v in batch.items()} for i in range(0, n, envs)]

    def re_encode() -> None:
        with torch.no_grad():
            for x in steps:
                model(x)
        model.zero_grad()
        model(batch).sum().backward()

    def keep_acting_graph() -> None:
        model.zero_grad()
        torch.cat([model(x) for x in steps]).sum().backward()

    return {name: round(1e3 * _time(fn, repeats) / n, 2)
            for name, fn in (("re_encode", re_encode), ("keep_acting_graph", keep_acting_graph))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 40, 400])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--modes", nargs="+", default=["finetune", "frozen", "cached", "none"],
                        choices=("finetune", "frozen", "cached", "none"))
    parser.add_argument("--graph-layers", type=int, default=2,
                        help="HGT layers per graph encoder (project default 2)")
    parser.add_argument("--compile", action="store_true",
                        help="time torch.compile(model, dynamic=True) instead of eager")
    parser.add_argument("--no-dedupe", action="store_true",
                        help="graph encoders without equal-node classes (per-node layers)")
    parser.add_argument("--acting-graph", type=int, nargs="*", default=[], metavar="ENVS",
                        help="acting batch sizes for the re-encode vs keep-graph comparison")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    warnings.filterwarnings("ignore", message="ResNet18 ImageNet weights")
    space, data = _observations(max(args.batches))
    results: dict[str, dict] = {}
    for vision in args.modes:
        torch.manual_seed(0)
        keys = [k for k in space.spaces if (k != "rgb" or vision in ("finetune", "frozen"))
                and (k != "rgb_features" or vision == "cached")]
        sub = spaces.Dict({k: space[k] for k in keys})
        # No acting memo: the forward timing repeats one batch, which the memo would serve
        # from memory (its effect on rollouts is measured by bench/train_throughput.py).
        model = ESSGGExtractor(sub, vision=vision, graph_layers=args.graph_layers,
                               acting_memo=False).train()
        model.lssg.dedupe = model.gssg.dedupe = not args.no_dedupe
        results[vision] = {"features_dim": model.features_dim}
        if args.compile:
            model = torch.compile(model, dynamic=True)
            first = preprocess_obs({k: torch.as_tensor(data[k][:1]) for k in keys}, sub)
            t0 = time.perf_counter()
            with torch.no_grad():
                model(first)
            results[vision]["compile_s"] = round(time.perf_counter() - t0, 1)
        for b in args.batches:
            batch = preprocess_obs({k: torch.as_tensor(data[k][:b]) for k in keys}, sub)

            def forward(m=model, x=batch) -> None:
                with torch.no_grad():
                    m(x)

            def train_step(m=model, x=batch) -> None:
                m.zero_grad()
                m(x).sum().backward()

            ops = _op_counts(forward)
            results[vision][f"batch_{b}"] = {
                "forward_samples_per_s": round(b / _time(forward, args.repeats), 1),
                "forward_backward_samples_per_s": round(b / _time(train_step, args.repeats), 1),
                "ops_forward": sum(ops.values()),
                "ops_forward_backward": sum(_op_counts(train_step).values()),
                "top_ops": dict(ops.most_common(6)),
            }
        if args.acting_graph:
            largest = preprocess_obs({k: torch.as_tensor(data[k]) for k in keys}, sub)
            results[vision][f"acting_graph_ms_per_step_{max(args.batches)}_steps"] = {
                f"envs_{e}": _acting_graph(model, largest, e, args.repeats)
                for e in args.acting_graph}
    out = {"bench": "extractor_throughput", "version": sb3_essgg.__version__,
           "threads": args.threads, "graph_layers": args.graph_layers, "image_size": 224,
           "compile": args.compile, "dedupe": not args.no_dedupe,
           "results": results}
    if {"cached", "frozen"} <= set(args.modes):
        b1 = f"batch_{args.batches[0]}"
        out[f"cached_speedup_vs_frozen_{b1}"] = round(
            results["cached"][b1]["forward_samples_per_s"]
            / results["frozen"][b1]["forward_samples_per_s"], 2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
