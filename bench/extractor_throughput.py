"""ESSGGExtractor speed per vision mode and batch size; prints JSON.

    python bench/extractor_throughput.py [--batches 1 40 400] [--threads 2] [--repeats 3]

For each vision mode (``finetune``, ``frozen``, ``cached``, ``none``) and batch size: samples/s
of the forward pass (no grad) and of forward + backward (training), on real ``ESSGG-v0``
observations (224×224 renders of random-walk poses on the training kitchens). ``cached`` reads
the 512-d frozen ResNet18 features instead of the image (see ``vision_cache.py``);
``cached_speedup_vs_frozen`` is the ratio of their forward samples/s, i.e. what precomputing
the backbone saves per step.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import preprocess_obs

import sb3_essgg
from sb3_essgg.features import ESSGGExtractor


def _observations(n: int, seed: int = 0) -> tuple[spaces.Dict, dict[str, np.ndarray]]:
    env = gym.make("ESSGG-v0", scenes="train")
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 40, 400])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    warnings.filterwarnings("ignore", message="ResNet18 ImageNet weights")
    space, data = _observations(max(args.batches))
    results: dict[str, dict] = {}
    for vision in ("finetune", "frozen", "cached", "none"):
        torch.manual_seed(0)
        keys = [k for k in space.spaces if (k != "rgb" or vision in ("finetune", "frozen"))
                and (k != "rgb_features" or vision == "cached")]
        sub = spaces.Dict({k: space[k] for k in keys})
        model = ESSGGExtractor(sub, vision=vision).train()
        results[vision] = {"features_dim": model.features_dim}
        for b in args.batches:
            batch = preprocess_obs({k: torch.as_tensor(data[k][:b]) for k in keys}, sub)

            def forward(m=model, x=batch) -> None:
                with torch.no_grad():
                    m(x)

            def train_step(m=model, x=batch) -> None:
                m.zero_grad()
                m(x).sum().backward()

            results[vision][f"batch_{b}"] = {
                "forward_samples_per_s": round(b / _time(forward, args.repeats), 1),
                "forward_backward_samples_per_s": round(b / _time(train_step, args.repeats), 1),
            }
    b1 = f"batch_{args.batches[0]}"
    speedup = (results["cached"][b1]["forward_samples_per_s"]
               / results["frozen"][b1]["forward_samples_per_s"])
    print(json.dumps({"bench": "extractor_throughput", "version": sb3_essgg.__version__,
                      "threads": args.threads, "image_size": 224, "results": results,
                      f"cached_speedup_vs_frozen_{b1}": round(speedup, 2)}, indent=2))


if __name__ == "__main__":
    main()
