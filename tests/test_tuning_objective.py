"""Tuning pieces without training: the length factor and scores on hand values, the samplers'
search spaces, the tuning flags and the storage settings."""

from __future__ import annotations

import optuna
import pytest
import sqlalchemy.exc

import sb3_essgg.tuning.storage as storage_mod
from sb3_essgg.tuning import EvalBlock, LengthObjective, RunScore, TrialScore, run_score
from sb3_essgg.tuning.options import split_tuning_argv
from sb3_essgg.tuning.report import TABLE_2, markdown_table, table_2_agent
from sb3_essgg.tuning.storage import make_storage, open_study_storage, redact
from sb3_essgg.zoo.samplers import ENV_KWARGS, SAMPLERS, SearchSpace, convert_params

F = LengthObjective()  # thesis: 25 steps, 5-step window, floor 0.9


@pytest.mark.parametrize(("steps", "factor"), [
    (0.0, 1.0), (1.0, 1.0), (24.99, 1.0), (25.0, 1.0),  # ≤ 25: no penalty
    (26.0, 0.98), (27.5, 0.95), (29.0, 0.92), (30.0, 0.9),  # linear 1.0 → 0.9
    (30.01, 0.0), (40.0, 0.0)])  # > 30: 0
def test_length_factor_hand_values(steps, factor):
    assert F.length_factor(steps) == pytest.approx(factor, abs=1e-12)


def test_score_and_custom_target_window_floor():
    assert F.score(0.8, 27.5) == pytest.approx(0.76)
    assert F.score(0.8, 31.0) == 0.0
    f = LengthObjective(target_steps=20, window=10, floor=0.5)
    assert f.length_factor(20) == 1.0 and f.length_factor(25) == pytest.approx(0.75)
    assert f.length_factor(30) == pytest.approx(0.5) and f.length_factor(30.5) == 0.0


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(target_steps=0), "target_steps"), (dict(window=-1), "window"),
    (dict(floor=1.5), "floor")])
def test_bad_objective_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LengthObjective(**kwargs)
    with pytest.raises(ValueError, match="mean_steps"):
        F.length_factor(float("nan"))
    with pytest.raises(ValueError, match="node_recall"):
        F.score(1.2, 10)


def test_run_score_uses_the_last_blocks_and_trial_means_runs():
    blocks = [EvalBlock(0.2, 40.0, 25), EvalBlock(0.6, 24.0, 25), EvalBlock(0.8, 28.0, 25)]
    last2 = run_score(blocks, F, last_blocks=2)
    # mean recall 0.7, mean steps 26 → f = 0.98
    assert (last2.node_recall, last2.mean_steps) == pytest.approx((0.7, 26.0))
    assert last2.length_factor == pytest.approx(0.98) and last2.value == pytest.approx(0.686)
    every = run_score(blocks, F, last_blocks=10)  # all three: mean steps 30.67 > 30 → 0
    assert every.blocks_used == 3 and every.length_factor == 0.0 and every.value == 0.0
    weighted = run_score([EvalBlock(1.0, 20.0, 30), EvalBlock(0.0, 40.0, 10)], F, 2)
    assert weighted.node_recall == pytest.approx(0.75) and weighted.mean_steps == 25.0
    with pytest.raises(ValueError, match="no evaluation block"):
        run_score([], F)
    with pytest.raises(ValueError, match="1 episode"):
        EvalBlock.from_episodes([], [])
    trial = TrialScore.mean_of([RunScore(0.8, 20.0, 1.0, 0.8, 2),
                                RunScore(0.9, 30.0, 0.9, 0.81, 2)])
    assert (trial.value, trial.node_recall, trial.mean_steps, trial.length_factor) == \
        pytest.approx((0.805, 0.85, 25.0, 0.95))


def _suggest(algo: str, space: SearchSpace) -> tuple[dict, dict]:
    trial = optuna.create_study().ask()
    out = SAMPLERS[algo](trial, 2, 1, {"essgg_search": space})
    return out, trial.params


@pytest.mark.parametrize("algo", ["a2c", "ppo", "ppo_lstm", "recurrent_a2c"])
def test_actor_critic_samplers_search_rho_and_betas_only(algo):
    out, params = _suggest(algo, SearchSpace())
    assert set(params) == {"step_penalty", "vf_coef", "ent_coef"}
    assert "policy_kwargs" not in out and set(out) == {ENV_KWARGS, "vf_coef", "ent_coef"}
    assert out[ENV_KWARGS] == {"step_penalty": params["step_penalty"]}
    assert 1e-3 <= params["step_penalty"] <= 0.1


def test_reinforce_and_search_options():
    out, params = _suggest("reinforce", SearchSpace())
    assert set(params) == {"step_penalty"} and set(out) == {ENV_KWARGS}
    out, params = _suggest("reinforce", SearchSpace("none", sample_lr=True))
    assert set(params) == {"learning_rate"} and ENV_KWARGS not in out
    for _ in range(5):  # the refinement stage: the 1e-3 grid inside the range
        out, params = _suggest("a2c", SearchSpace((0.010, 0.020)))
        rho = out[ENV_KWARGS]["step_penalty"]
        assert 0.010 <= rho <= 0.020 and round(rho * 1000, 6) == round(rho * 1000)
    assert convert_params({"step_penalty": 0.02, "vf_coef": 0.5}) == {
        "vf_coef": 0.5, ENV_KWARGS: {"step_penalty": 0.02}}


@pytest.mark.parametrize("text", ["fine", "0.02:0.01", "0.0105:0.02", "0:0.01", "1:2:3"])
def test_bad_step_penalty_range(text):
    with pytest.raises(ValueError, match="--step-penalty-range"):
        SearchSpace.parse_step_penalty(text)


def test_tuning_flags_are_removed_and_optimize_gets_defaults():
    argv = ["--algo", "a2c", "--conf-file", "hyperparams/a2c_graph.py", "-optimize",
            "--seeds-per-trial", "3", "--step-penalty-range", "0.005:0.030", "-f", "runs",
            "--target-steps", "20", "--max-retry", "0", "--sample-lr"]
    zoo, opts = split_tuning_argv(argv)
    assert zoo[:6] == ["--algo", "a2c", "--conf-file", "hyperparams/a2c_graph.py",
                       "-optimize", "-f"]
    assert zoo[7:] == ["--eval-episodes", "25", "--storage", "sqlite:///runs/optuna/essgg.db",
                       "--study-name", "a2c-a2c_graph"]
    assert opts.seeds_per_trial == 3 and opts.objective.target_steps == 20
    assert opts.search == SearchSpace((0.005, 0.03), sample_lr=True) and opts.max_retry == 0
    given = ["--algo", "ppo", "-optimize", "--eval-episodes", "5", "--storage", "x.log",
             "--study-name", "s"]
    assert split_tuning_argv(given)[0] == given
    assert split_tuning_argv(["--algo", "a2c"])[0] == ["--algo", "a2c"]  # training: unchanged
    with pytest.raises(SystemExit) as exit_:  # a usage error (more: tests/test_arguments.py)
        split_tuning_argv(["--seeds-per-trial", "0"])
    assert exit_.value.code == 2


def test_storage_settings_and_redaction(tmp_path):
    url = f"sqlite:///{tmp_path}/sub/s.db"
    storage = make_storage(url, heartbeat_interval=5, max_retry=2)
    assert (tmp_path / "sub").is_dir() and storage.get_heartbeat_interval() == 5
    assert storage.grace_period == 10
    with pytest.raises(ValueError, match="--grace-period"):
        make_storage(url, heartbeat_interval=5, grace_period=5)
    with pytest.raises(ValueError, match="--heartbeat-interval"):
        make_storage(url, heartbeat_interval=0)
    assert redact("postgresql+psycopg://u:secret@host:5432/db") == \
        "postgresql+psycopg://u:***@host:5432/db"


def test_storage_opening_waits_out_a_schema_race(tmp_path, monkeypatch):
    """A worker creating a fresh database's tables makes a second opener fail with ``table
    alembic_version already exists`` (seen in CI; PostgreSQL: ``DuplicateTable``, a
    ProgrammingError); both openers retry until it is complete."""
    url = f"sqlite:///{tmp_path}/s.db"
    make_storage(url)
    calls = []
    real = storage_mod.RDBStorage

    def racing(*args, **kwargs):
        calls.append(args[0])
        if len(calls) % 2:  # every first attempt loses the race, as in sqlite then PostgreSQL
            error = (sqlalchemy.exc.OperationalError if len(calls) == 1
                     else sqlalchemy.exc.ProgrammingError)
            raise error("CREATE TABLE studies", {}, Exception("already exists"))
        return real(*args, **kwargs)

    monkeypatch.setattr(storage_mod, "RDBStorage", racing)
    monkeypatch.setattr(storage_mod.time, "sleep", lambda s: None)
    assert isinstance(open_study_storage(url), real) and len(calls) == 2
    assert isinstance(make_storage(url), real) and len(calls) == 4

    def always(*args, **kwargs):
        raise sqlalchemy.exc.OperationalError("SELECT", {}, Exception("disk I/O error"))

    monkeypatch.setattr(storage_mod, "RDBStorage", always)
    with pytest.raises(sqlalchemy.exc.OperationalError, match="disk I/O"):
        open_study_storage(url)


def test_table_2_and_markdown():
    assert TABLE_2[table_2_agent("recurrent_a2c", "lstm")] == {
        "step_penalty": 0.014, "vf_coef": 1.0, "ent_coef": 0.03}
    assert TABLE_2[table_2_agent("reinforce", "transformer")] == {"step_penalty": 0.037}
    assert table_2_agent("a2c", None) == "A2C-LSTM"
    import pandas as pd

    assert markdown_table(pd.DataFrame({"a": [1], "b": [0.123456]})).splitlines() == [
        "| a | b |", "| --- | --- |", "| 1 | 0.1235 |"]
