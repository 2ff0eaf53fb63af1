"""Training throughput of the four thesis agents and two SB3 baselines on ESSGG-v0; prints JSON.

    python bench/train_throughput.py [--vision cached|none|finetune] [--agents NAME ...]
        [--iterations 3] [--n-envs 1] [--threads 1] [--scenes train] [--repeats 3]
        [--reinforce-episodes N] [--graph-layers 2] [--no-acting-memo] [--out FILE]

Agents: ``a2c_lstm``, ``a2c_transformer``, ``reinforce_lstm``, ``reinforce_transformer`` (the
thesis configs of :mod:`sb3_essgg.zoo.thesis`: encoder of thesis size, sequence core, MLP),
``sb3_a2c`` (SB3 A2C, ``MultiInputPolicy`` with the same extractor, pi/vf [512, 512]) and
``recurrent_ppo`` (sb3-contrib, 2-layer LSTM 512, one epoch on one full batch so that its
update costs what an A2C update does). Each agent runs in its own process (so its peak RSS is
its own): one warm-up iteration (rollout + update), then ``--iterations`` timed ones.

Per agent: ``steps_per_s`` (env steps / wall time of rollouts + updates), ``rollout_s`` and
``update_s`` per iteration, ``limit_steps_per_s`` = batch steps ÷ the time of a pure forward +
backward of the same model on the last update's batch (no env, no acting, no optimiser step),
``ratio_to_limit`` (target ≥ 0.85), ``ms_per_step`` (extractor forward while acting, rollout,
update, limit) with ``ratio_bound_acting_forward`` = limit ÷ (limit + acting forward): the best
ratio a design that encodes each step once to act and again to learn can reach;
``thesis_protocol_min`` = 266k steps (1000 macro-episodes × 10 kitchens) ÷ ``steps_per_s``
(target ≤ 30 with cached vision) and ``peak_rss_mb``. The cost terms: ``model_work_ms_per_step``
= the whole policy's acting forward per env step (``ms_per_step.acting_policy``) + the
update's forward + backward share (``limit_fwd_bwd`` × ``trained_steps_fraction``, the steps
trained per step acted: below 1 for REINFORCE with several envs, which drops the episodes still
running at an update); ``overhead_fraction`` = 1 − model work ÷
measured ms per step (target ≤ 0.15); ``protocol_minutes`` (= ``thesis_protocol_min``).

The script also times checkouts from before the sb3-contrib-like layout (``PYTHONPATH`` set to
one), so old and new code can be compared side by side with the same measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
AGENTS = ("a2c_lstm", "a2c_transformer", "reinforce_lstm", "reinforce_transformer", "sb3_a2c",
          "recurrent_ppo")
THESIS_STEPS = 266_000


def _package_api() -> dict[str, Any]:
    """The package names the bench uses. Checkouts before the sb3-contrib-like layout (e.g.
    66f787f) kept the algorithms and configs in ``sb3_essgg.algos`` and had no acting memo;
    accepting both lets one bench time old and new code side by side (``PYTHONPATH``)."""
    try:
        from sb3_essgg.callbacks import ActingMemoCallback
        from sb3_essgg.recurrent_a2c import RecurrentA2C
        from sb3_essgg.reinforce import REINFORCE
        from sb3_essgg.zoo import ZOO_ALGOS
        from sb3_essgg.zoo.thesis import thesis_hyperparams
    except ImportError:
        from sb3_essgg.algos import REINFORCE, ZOO_ALGOS, RecurrentA2C
        from sb3_essgg.algos.thesis import thesis_hyperparams
        ActingMemoCallback = None
    return dict(RecurrentA2C=RecurrentA2C, REINFORCE=REINFORCE, ZOO_ALGOS=ZOO_ALGOS,
                thesis_hyperparams=thesis_hyperparams, ActingMemoCallback=ActingMemoCallback)


def _env(vision: str, n_envs: int, scenes: str, step_penalty: float, seed: int):
    from stable_baselines3.common.env_util import make_vec_env

    wrapper = None
    if vision == "cached":
        from sb3_essgg.features.vision_cache import CachedVisionWrapper as wrapper
    kwargs = dict(scenes=scenes, step_penalty=step_penalty, scene_sampling="cycle",
                  observe_rgb=vision == "finetune")
    return make_vec_env("ESSGG-v0", n_envs=n_envs, seed=seed, env_kwargs=kwargs,
                        wrapper_class=wrapper)


def build(agent: str, vision: str, n_envs: int, scenes: str, seed: int = 0,
          reinforce_episodes: int | None = None, graph_layers: int = 2,
          acting_memo: bool = True) -> Any:
    """The model of ``agent`` with thesis sizes (HGT layers per graph encoder:
    ``graph_layers``; the extractor's ``acting_memo``) on a fresh VecEnv."""
    from sb3_essgg.features import ESSGGExtractor

    api = _package_api()
    # only a non-default memo setting is passed, so that code without the memo builds too
    memo_kwargs = {} if acting_memo else {"acting_memo": False}
    if agent in ("sb3_a2c", "recurrent_ppo"):
        env = _env(vision, n_envs, scenes, 0.014, seed)
        extractor = dict(features_extractor_class=ESSGGExtractor,
                         features_extractor_kwargs={"vision": vision,
                                                    "graph_layers": graph_layers,
                                                    **memo_kwargs},
                         net_arch={"pi": [512, 512], "vf": [512, 512]})
        common = dict(learning_rate=1e-4, n_steps=40, gamma=0.99, gae_lambda=1.0, vf_coef=1.0,
                      ent_coef=0.03, max_grad_norm=0.5, seed=seed, device="cpu")
        if agent == "sb3_a2c":
            from stable_baselines3 import A2C

            return A2C("MultiInputPolicy", env, policy_kwargs=extractor, **common)
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO("MultiInputLstmPolicy", env, batch_size=40 * n_envs, n_epochs=1,
                            policy_kwargs=dict(extractor, lstm_hidden_size=512,
                                               n_lstm_layers=2), **common)
    algo, sequence_model = agent.rsplit("_", 1)
    algo = "recurrent_a2c" if algo == "a2c" else algo
    hp = api["thesis_hyperparams"](algo, sequence_model, vision)
    env = _env(vision, n_envs, scenes, hp["env_kwargs"]["step_penalty"], seed)
    skip = {"policy", "n_timesteps", "n_envs", "env_kwargs", "env_wrapper", "callback",
            "monitor_kwargs"}  # zoo-only keys
    kwargs = {k: v for k, v in hp.items() if k not in skip}
    if reinforce_episodes and algo == "reinforce":
        kwargs["n_episodes"] = reinforce_episodes
    kwargs["policy_kwargs"]["features_extractor_kwargs"].update(graph_layers=graph_layers,
                                                                **memo_kwargs)
    return api["ZOO_ALGOS"][algo]("SequencePolicy", env, seed=seed, device="cpu", **kwargs)


def _loss_of_batch(model: Any) -> Any:
    """Forward pass of the last update's batch as one scalar (all outputs contribute)."""
    api = _package_api()
    if isinstance(model, api["RecurrentA2C"]):
        values, log_prob, entropy = model.evaluate_rollout(model.rollout_buffer.sequences())
        return values.mean() + log_prob.mean() + entropy.mean()
    if isinstance(model, api["REINFORCE"]):
        log_prob, entropy = model.evaluate_batch(model.rollout_buffer.batch())
        return log_prob.mean() + entropy.mean()
    data = next(model.rollout_buffer.get(model.n_steps * model.n_envs))
    if hasattr(data, "lstm_states"):
        values, log_prob, entropy = model.policy.evaluate_actions(
            data.observations, data.actions, data.lstm_states, data.episode_starts)
    else:
        values, log_prob, entropy = model.policy.evaluate_actions(data.observations,
                                                                  data.actions)
    return values.mean() + log_prob.mean() + entropy.mean()


def _batch_steps(model: Any) -> int:
    if isinstance(model, _package_api()["REINFORCE"]):
        return int(model.rollout_buffer.batch().lengths.sum())
    return model.n_steps * model.n_envs


def measure(model: Any, iterations: int, warmup: int = 1, repeats: int = 3) -> dict[str, Any]:
    """Time ``warmup`` + ``iterations`` learn iterations and the fwd+bwd limit."""
    memo_callback = _package_api()["ActingMemoCallback"]
    # SB3's algorithms act with the memo through the callback (as the zoo configs list it);
    # this project's algorithms open it themselves, and it does nothing with acting_memo=False
    _, callback = model._setup_learn(10**9, memo_callback and memo_callback(),
                                     reset_num_timesteps=True)
    callback.on_training_start(locals(), globals())
    rollout, update, steps, batch = [], [], 0, []
    extractor, policy = model.policy.features_extractor, model.policy
    acting = {"on": False}
    timed_s = {"extractor": 0.0, "policy": 0.0}  # seconds spent while acting

    def time_while_acting(obj: Any, name: str, key: str) -> None:
        """Wrap ``obj.<name>`` (as an instance attribute) to add its time to ``timed_s[key]``."""
        fn = getattr(obj, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            out = fn(*args, **kwargs)
            if acting["on"]:
                timed_s[key] += time.perf_counter() - t
            return out

        setattr(obj, name, timed)

    time_while_acting(extractor, "forward", "extractor")
    # the whole policy's acting forward (extractor, core, heads, sampling) at the acting batch
    act_name = "act" if hasattr(policy, "act") else "forward"
    time_while_acting(policy, act_name, "policy")
    for i in range(warmup + iterations):
        before = model.num_timesteps
        acting.update(on=i >= warmup)
        t0 = time.perf_counter()
        model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
        t1 = time.perf_counter()
        acting.update(on=False)
        model.train()
        t2 = time.perf_counter()
        if i >= warmup:
            rollout.append(t1 - t0)
            update.append(t2 - t1)
            steps += model.num_timesteps - before
            batch.append(_batch_steps(model))
    del extractor.forward
    delattr(policy, act_name)
    model.policy.set_training_mode(True)
    fb = []
    for _ in range(repeats):
        model.policy.optimizer.zero_grad()
        t0 = time.perf_counter()
        _loss_of_batch(model).backward()
        fb.append(time.perf_counter() - t0)
    wall = sum(rollout) + sum(update)
    sps = steps / wall
    limit = _batch_steps(model) / float(np.median(fb))
    act_ms = 1e3 * timed_s["extractor"] / steps
    policy_act_ms = 1e3 * timed_s["policy"] / steps
    # the model work: the necessary arithmetic per env step = acting forward + the
    # update's forward + backward share; everything else (env, buffers, Python, SB3) is overhead.
    # The share is per *trained* step: REINFORCE drops the episodes still running at an update
    # (several envs), so fewer steps are trained than acted.
    trained = sum(batch) / steps
    model_work_ms = policy_act_ms + trained * 1e3 / limit
    return {
        "model_work_ms_per_step": round(model_work_ms, 2),
        "overhead_fraction": round(1 - model_work_ms / (1e3 / sps), 3),
        "protocol_minutes": round(THESIS_STEPS / sps / 60, 1),
        "steps_per_s": round(sps, 2), "limit_steps_per_s": round(limit, 2),
        "ratio_to_limit": round(sps / limit, 3),
        "trained_steps_fraction": round(trained, 3),
        # per env step: the extractor's forward while acting, the whole rollout, the update,
        # and the limit's forward + backward; the last ratio is the best any implementation
        # that recomputes the features in the update could reach (acting forward only)
        "ms_per_step": {"acting_extractor": round(act_ms, 2),
                        "acting_policy": round(policy_act_ms, 2),
                        "rollout": round(1e3 * sum(rollout) / steps, 2),
                        "update": round(1e3 * sum(update) / steps, 2),
                        "limit_fwd_bwd": round(1e3 / limit, 2)},
        "ratio_bound_acting_forward": round((1e3 / limit) / (1e3 / limit + act_ms), 3),
        "rollout_s_per_iter": round(float(np.mean(rollout)), 3),
        "update_s_per_iter": round(float(np.mean(update)), 3),
        "fwd_bwd_s": round(float(np.median(fb)), 3), "batch_steps": batch,
        "timed_steps": steps,
        "thesis_protocol_min": round(THESIS_STEPS / sps / 60, 1),
    }


def worker(args: argparse.Namespace) -> dict[str, Any]:
    import torch

    import sb3_essgg  # noqa: F401  (registers ESSGG-v0)

    torch.set_num_threads(args.threads)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    model = build(args.worker, args.vision, args.n_envs, args.scenes,
                  reinforce_episodes=args.reinforce_episodes, graph_layers=args.graph_layers,
                  acting_memo=not args.no_acting_memo)
    setup = time.perf_counter() - t0
    out = measure(model, args.iterations, repeats=args.repeats)
    out.update(setup_s=round(setup, 1),
               peak_rss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
               load_avg_1min=[round(load, 2), round(os.getloadavg()[0], 2)])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--vision", choices=("none", "finetune", "cached"), default="cached")
    parser.add_argument("--agents", nargs="+", choices=AGENTS, default=list(AGENTS))
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--n-envs", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--scenes", default="train")
    parser.add_argument("--repeats", type=int, default=3, help="fwd+bwd timings (median)")
    parser.add_argument("--reinforce-episodes", type=int,
                        help="override REINFORCE's n_episodes (thesis config: 10)")
    parser.add_argument("--graph-layers", type=int, default=2,
                        help="HGT layers per graph encoder (project default 2)")
    parser.add_argument("--no-acting-memo", action="store_true",
                        help="extractor without the acting memo (features/state_memo.py)")
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    parser.add_argument("--worker", choices=AGENTS, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args)))
        return
    results: dict[str, Any] = {
        "setting": {"vision": args.vision, "n_envs": args.n_envs, "threads": args.threads,
                    "iterations": args.iterations, "scenes": args.scenes,
                    "reinforce_episodes": args.reinforce_episodes or 10,
                    "graph_layers": args.graph_layers, "acting_memo": not args.no_acting_memo,
                    "cpus": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                    "targets": {"ratio_to_limit": 0.85, "thesis_protocol_min_cached": 30}},
        "agents": {}}
    for agent in args.agents:
        cmd = [sys.executable, __file__, "--worker", agent, "--vision", args.vision,
               "--iterations", str(args.iterations), "--n-envs", str(args.n_envs),
               "--threads", str(args.threads), "--scenes", args.scenes,
               "--repeats", str(args.repeats), "--graph-layers", str(args.graph_layers)]
        if args.no_acting_memo:
            cmd.append("--no-acting-memo")
        if args.reinforce_episodes:
            cmd += ["--reinforce-episodes", str(args.reinforce_episodes)]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if proc.returncode != 0:
            results["agents"][agent] = {"error": proc.stderr.strip().splitlines()[-1:]}
        else:
            results["agents"][agent] = json.loads(proc.stdout.strip().splitlines()[-1])
        r = results["agents"][agent]
        line = (f"error {r['error']}" if "error" in r else
                f"{r['steps_per_s']:>7.1f} steps/s  limit {r['limit_steps_per_s']:>7.1f}  "
                f"ratio {r['ratio_to_limit']:.2f} (bound {r['ratio_bound_acting_forward']:.2f})  "
                f"model work {r['model_work_ms_per_step']:.2f} ms  "
                f"overhead {r['overhead_fraction']:.2f}  "
                f"thesis {r['thesis_protocol_min']:>6.1f} min  "
                f"{r['peak_rss_mb']} MB")
        print(f"{agent:<22} {line}", file=sys.stderr)
    text = json.dumps(results, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
