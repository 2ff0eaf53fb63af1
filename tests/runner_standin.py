"""The ablation runner with training replaced by a stand-in (tests of its bookkeeping).

``train_main`` writes a model zip holding only its step count and a Monitor CSV, and the
trained agent is a random walk; the runner's own bookkeeping (run list, settings records,
resume, evaluation tables, baselines, report) runs for real on the smoke preset's 10-step
episodes. Its fixtures ``no_training`` and ``preset`` are a plugin of ``conftest.py``.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest

from sb3_essgg.agents.random_walk import RandomWalkAgent
from sb3_essgg.experiments import ablation, evaluation

RUN = "a2c_lstm-every_step-s0"
ONE = ["--agents", "a2c_lstm", "--no-report"]


def fake_train_main(argv: list[str]) -> None:
    """The zoo's training, minus the training: the next experiment folder with a final model
    zip of ``-n`` steps and a Monitor CSV of 10-step episodes."""
    opt = dict(zip(argv[::2], argv[1::2], strict=False))
    logs, steps = Path(opt["-f"]) / opt["--algo"], int(opt["-n"])
    k = 1 + max((int(p.name.rsplit("_", 1)[1]) for p in logs.glob("ESSGG-v0_*")), default=0)
    exp = logs / f"ESSGG-v0_{k}"
    exp.mkdir(parents=True)
    with zipfile.ZipFile(exp / "ESSGG-v0.zip", "w") as zf:
        zf.writestr("data", json.dumps({"num_timesteps": steps}))
    rows = "".join(f"1.0,10,{i},0.5,0.4,10,2.0,0.9\n" for i in range(steps // 10))
    (exp / "0.monitor.csv").write_text(
        '#{"t_start": 0}\nr,l,t,node_recall,edge_recall,steps,path_length,move_success_rate\n'
        + rows)


@pytest.fixture
def no_training(monkeypatch):
    """Training and the trained policy replaced; everything the runner records stays real."""
    import sb3_essgg.train

    monkeypatch.setattr(sb3_essgg.train, "train_main", fake_train_main)
    monkeypatch.setattr(evaluation, "_load_model", lambda spec, ckpt: (RandomWalkAgent(
        stop_prob=0.2, seed=spec.seed), {}))
    monkeypatch.setattr(evaluation, "_play_model",
                        lambda spec, model, config, split, episodes, **_:
                        evaluation.play_baseline(lambda _: model, split, spec.eval,
                                                 spec.visibility_update, spec.seed, episodes,
                                                 visibility=spec.visibility))


@pytest.fixture
def preset(tmp_path) -> Path:
    """The smoke preset with 2 evaluation episodes (the oracle's plays dominate the time)."""
    smoke = ablation.load_preset("smoke")
    smoke["eval"].update(episodes=2, curve_episodes=1)
    path = tmp_path / "smoke2.yml"
    path.write_text(json.dumps(smoke))  # JSON is YAML
    return path


def run_main(out: Path, preset: Path, *extra: str) -> list[dict]:
    return ablation.main(["--preset", str(preset), *ONE, "--out", str(out), *extra])
