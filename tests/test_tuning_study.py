"""``train.py -optimize`` for every algorithm family on a tiny setting (one kitchen, 8-step
episodes, tiny policies): trials carry the tuning attributes and params, the sampled ρ reaches
the training and the evaluation env, a study refuses another protocol, and the report CLI."""

from __future__ import annotations

import json

import optuna
import pytest

from sb3_essgg.train import train_main
from sb3_essgg.tuning import manager as manager_mod
from sb3_essgg.tuning import report

pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("one_torch_thread")]

ENV = '{"scenes": ["FloorPlan4"], "observe_rgb": False, "max_steps": 8, "step_penalty": 0.014}'
EXTRACTOR = '{"vision": "none", "graph_hidden": 8, "graph_heads": 2}'
SEQ = ('"policy": "SequencePolicy", "policy_kwargs": {"sequence_model": "lstm", '
       '"hidden_dim": 8, "n_layers": 1, "trunk_arch": [8], "net_arch": %s, '
       f'"features_extractor_kwargs": {EXTRACTOR}}}')
SB3 = ('"policy": "%s", "policy_kwargs": {"features_extractor_class": ESSGGExtractor, '
       f'"features_extractor_kwargs": {EXTRACTOR}, "net_arch": [8]%s}}')
CONFIGS = {
    "a2c": SB3 % ("MultiInputPolicy", "") + ', "n_steps": 4, "vf_coef": 1.0, "ent_coef": 0.03',
    "ppo": SB3 % ("MultiInputPolicy", "")
    + ', "n_steps": 8, "batch_size": 8, "n_epochs": 1, "vf_coef": 1.0, "ent_coef": 0.03',
    "ppo_lstm": SB3 % ("MultiInputLstmPolicy", ', "lstm_hidden_size": 8')
    + ', "n_steps": 8, "batch_size": 8, "n_epochs": 1',
    "recurrent_a2c": SEQ % '{"pi": [8], "vf": [8]}' + ', "n_steps": 8',
    "reinforce": SEQ % '{"pi": [8]}' + ', "n_episodes": 2',
}
CONF = '''from sb3_essgg.features import ESSGGExtractor
hyperparams = {"ESSGG-v0": {%s, "n_timesteps": 1000, "n_envs": 2, "learning_rate": 1e-4,
    "max_grad_norm": 0.5, "env_kwargs": %s,
    "callback": "sb3_essgg.callbacks.EpisodeMetricsCallback"}}
'''


def optimize(tmp_path, algo: str, *extra: str, n: str = "64") -> str:
    conf = tmp_path / f"tiny_{algo}.py"
    conf.write_text(CONF % (CONFIGS[algo], ENV))
    storage = f"sqlite:///{tmp_path}/study.db"
    train_main(["--algo", algo, "--env", "ESSGG-v0", "--conf-file", str(conf), "-n", n,
                    "-f", str(tmp_path / "logs"), "-optimize", "--n-trials", "2",
                    "--n-evaluations", "2", "--eval-episodes", "3", "--sampler", "random",
                    "--pruner", "none", "--seed", "0", "--num-threads", "1",
                    "--storage", storage, "--study-name", algo, *extra])
    return storage


@pytest.fixture
def env_penalties(monkeypatch):
    """(is_eval_env, ρ of the env built) for every env the manager builds."""
    seen: list[tuple[bool, float]] = []
    original = manager_mod.TuningExperimentManager.create_envs

    def spy(self, n_envs, eval_env=False, no_log=False):
        venv = original(self, n_envs, eval_env=eval_env, no_log=no_log)
        seen.extend((eval_env, e.unwrapped.reward_config.step_penalty) for e in venv.envs)
        return venv

    monkeypatch.setattr(manager_mod.TuningExperimentManager, "create_envs", spy)
    return seen


@pytest.mark.parametrize("algo", sorted(CONFIGS))
def test_two_trial_study_per_algorithm(algo, tmp_path, env_penalties):
    seeds = 2 if algo == "a2c" else 1
    storage = optimize(tmp_path, algo, "--seeds-per-trial", str(seeds))
    study = optuna.load_study(study_name=algo, storage=storage)
    trials = study.trials
    assert [t.number for t in trials] == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    names = {"step_penalty"} if algo == "reinforce" else {"step_penalty", "vf_coef", "ent_coef"}
    built = env_penalties[1:]  # [0]: the zoo's set-up env, with the config's ρ
    assert env_penalties[0] == (False, 0.014)
    for t in trials:
        assert set(t.params) == names
        attrs = t.user_attrs
        assert 0 <= attrs["node_recall"] <= 1 and 1 <= attrs["mean_steps"] <= 8
        assert attrs["length_factor"] == 1.0  # 8-step cap < 25
        assert attrs["seeds"] == list(range(seeds)) and len(attrs["seed_values"]) == seeds
        assert t.value == pytest.approx(sum(attrs["seed_values"]) / seeds)
        assert t.value == pytest.approx(attrs["node_recall"] * attrs["length_factor"])
        # one report per evaluation, counted over the seeds (≥ 2 evaluations per run)
        assert sorted(t.intermediate_values) == list(range(1, len(t.intermediate_values) + 1))
        assert len(t.intermediate_values) >= 2 * seeds
        # the sampled ρ reached the training env and the evaluation env of every run
        rho = t.params["step_penalty"]
        mine, built = built[:3 * seeds], built[3 * seeds:]  # 2 train envs + 1 eval env a run
        assert {(ev, round(p, 12)) for ev, p in mine} == {(False, round(rho, 12)),
                                                         (True, round(rho, 12))}
    assert not built
    assert study.user_attrs["essgg_protocol"]["algo"] == algo


def test_study_refuses_another_protocol_and_reports(tmp_path):
    storage = optimize(tmp_path, "a2c", "--enqueue-defaults")
    first = optuna.load_study(study_name="a2c", storage=storage).trials[0]
    assert first.params == {"step_penalty": 0.014, "vf_coef": 1.0, "ent_coef": 0.03}
    with pytest.raises(ValueError, match="another protocol.*n_timesteps: study 64, this run 72"):
        optimize(tmp_path, "a2c", n="72")
    out = tmp_path / "report"
    summary = report.main(["--storage", storage, "--study-name", "a2c", "--out", str(out),
                           "--top-k", "1"])
    study = optuna.load_study(study_name="a2c", storage=storage)
    assert summary["best"]["number"] == study.best_trial.number
    assert summary["counts"]["COMPLETE"] == 2 and summary["table_2_agent"] == "A2C-LSTM"
    assert summary["baseline"]["number"] == 0 and summary["baseline"]["step_penalty"] == 0.014
    for png in ("history", "importances", "rho_steps"):
        assert (out / f"{png}.png").stat().st_size > 1000, png
    md = (out / "summary.md").read_text()
    assert "| step_penalty |" in md and "Table 2 (A2C-LSTM)" in md and "--trial-id" in md
    assert "The config's own values (`--enqueue-defaults`, trial 0" in md
    assert json.loads((out / "summary.json").read_text())["study"] == "a2c"
    with pytest.raises(ValueError, match="'nope': not in"):
        report.main(["--storage", storage, "--study-name", "nope", "--out", str(out)])


def test_trial_id_retrains_with_the_trials_rho(tmp_path, capsys):
    """--trial-id N (0 included, which rl-zoo3 2.9 skips) puts the trial's ρ into the env
    kwargs and its β into the model."""
    import yaml

    from sb3_essgg.checkpoints import experiment_dir

    storage = optimize(tmp_path, "a2c", "--enqueue-defaults")
    study = optuna.load_study(study_name="a2c", storage=storage)
    conf = tmp_path / "tiny_a2c.py"
    for number in (0, 1):
        logs = tmp_path / f"retrain{number}"
        train_main(["--algo", "a2c", "--env", "ESSGG-v0", "--conf-file", str(conf), "-n",
                        "8", "-f", str(logs), "--storage", storage, "--study-name", "a2c",
                        "--trial-id", str(number), "--eval-freq", "-1", "--num-threads", "1"])
        trial = study.trials[number]
        assert f"env kwargs from trial {number}: {{'step_penalty': " in capsys.readouterr().out
        saved = dict(yaml.unsafe_load((experiment_dir(logs, "a2c") / "ESSGG-v0" / "config.yml")
                                      .read_text()))
        assert saved["env_kwargs"]["step_penalty"] == trial.params["step_penalty"]
        assert saved["env_kwargs"]["scenes"] == ["FloorPlan4"]  # the rest of the config kept
        assert saved["vf_coef"] == trial.params["vf_coef"]
