"""Run identity of the ablation runner: what a rerun reuses, recomputes or refuses, and the
errors of bad presets and corrupt bookkeeping files.

Training is replaced by a stand-in zoo (``train_main`` writes a model zip holding only its step
count and a Monitor CSV) and the trained agent by a random walk; the runner's own bookkeeping
(run list, settings records, resume, evaluation tables, baselines, report) runs for real on
the smoke preset's 10-step episodes.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from runner_standin import ONE, RUN, run_main

from sb3_essgg.experiments import ablation, report, runs, segments
from sb3_essgg.experiments.episodes import read_table
from sb3_essgg.experiments.identity import differences, settings_hash
from sb3_essgg.experiments.inventory import inventory
from sb3_essgg.experiments.invocations import read_invocations
from sb3_essgg.experiments.report import write_report
from sb3_essgg.experiments.schema import PresetError
from sb3_essgg.io import CorruptFileError


def _status(results: list[dict]) -> dict[str, str]:
    return {r["run"]: r["status"] for r in results}


def test_settings_hash_is_canonical_and_differences_name_the_keys():
    a = {"timesteps": 200, "hyperparams": {"n_steps": 8, "policy_kwargs": {"net": (32,)}}}
    b = {"hyperparams": {"policy_kwargs": {"net": [32]}, "n_steps": 8}, "timesteps": 200}
    assert settings_hash(a) == settings_hash(b)  # key order and tuple/list do not matter
    c = {**b, "hyperparams": {**b["hyperparams"], "n_steps": 16}}
    assert settings_hash(c) != settings_hash(a)
    assert differences(a, c) == "hyperparams.n_steps: 8 → 16"
    with pytest.raises(TypeError, match="has no stable JSON form"):
        settings_hash({"x": object()})


def test_rerun_with_other_timesteps_is_refused_then_replaced(tmp_path, preset, no_training):
    out = tmp_path / "out"
    assert _status(run_main(out, preset)) == {RUN: "done", "baselines-every_step-s0": "done"}
    stamp = (out / "runs" / RUN / "result.json").stat().st_mtime_ns
    assert set(_status(run_main(out, preset)).values()) == {"skipped"}  # same settings: reused
    with pytest.raises(SystemExit, match=rf"(?s)'{out}/runs/{RUN}' was trained with other "
                                         r"settings .*timesteps: 200 → 400.*fresh --out, or "
                                         r"--replace"):
        run_main(out, preset, "--timesteps", "400")
    assert (out / "runs" / RUN / "result.json").stat().st_mtime_ns == stamp  # untouched
    status = _status(run_main(out, preset, "--timesteps", "400", "--replace"))
    assert status == {RUN: "done", "baselines-every_step-s0": "skipped"}
    moved = out / "replaced" / f"{RUN}-1"
    assert json.loads((moved / "result.json").read_text())["steps"] == 200  # kept, not lost
    assert json.loads((out / "runs" / RUN / "result.json").read_text())["steps"] == 400


def test_extend_trains_a_run_on_as_one_more_segment(tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    run_dir = out / "runs" / RUN
    assert _status(run_main(out, preset, "--timesteps", "400", "--extend"))[RUN] == "done"
    segments = json.loads((run_dir / "progress.json").read_text())["segments"]
    assert [s["offset"] for s in segments] == [0, 200]  # the first 200 steps kept
    record = json.loads((run_dir / "settings.json").read_text())
    assert record["settings"]["timesteps"] == 400
    assert [e["timesteps"] for e in record["extended_from"]] == [200]
    assert json.loads((run_dir / "result.json").read_text())["steps"] == 400
    assert not (out / "replaced").exists()
    # fewer steps is not an extension: refused like any other difference
    with pytest.raises(SystemExit, match=r"(?s)timesteps: 400 → 300\); --extend: needs more "
                                         r"timesteps than the 400 trained.*--replace"):
        run_main(out, preset, "--timesteps", "300", "--extend")


def test_extend_refuses_a_run_whose_every_checkpoint_is_unreadable(tmp_path, preset,
                                                                  no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    run_dir = out / "runs" / RUN
    (ckpt,) = run_dir.glob("logs/*/*/*.zip")
    ckpt.write_bytes(ckpt.read_bytes()[:20])  # truncated: training on would start at step 0
    before = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    name = ckpt.relative_to(run_dir)
    with pytest.raises(SystemExit, match=rf"(?s)run folder '{run_dir}'.*--extend: every "
                                         rf"checkpoint is unreadable \({name}\), so training "
                                         r"on would start again from step 0: --replace to "
                                         "retrain the run from scratch"):
        run_main(out, preset, "--timesteps", "400", "--extend")
    assert {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == before


def test_extend_extends_nothing_when_another_folder_is_refused(tmp_path, preset, no_training):
    out = tmp_path / "out"
    two = ["--agents", "a2c_lstm", "reinforce_lstm"]
    run_main(out, preset, *two)
    other = out / "runs" / "reinforce_lstm-every_step-s0" / "settings.json"
    record = json.loads(other.read_text())
    record["settings"]["seed"] = 5  # trained with another seed: not an extension
    other.write_text(json.dumps(record))
    with pytest.raises(SystemExit, match=r"(?s)reinforce_lstm.*--extend: settings other than "
                                         r"timesteps differ \(seed\)"):
        run_main(out, preset, *two, "--timesteps", "400", "--extend")
    kept = json.loads((out / "runs" / RUN / "settings.json").read_text())
    assert kept["settings"]["timesteps"] == 200 and "extended_from" not in kept


def test_extension_is_refused_for_other_settings_and_length_schedules(tmp_path, preset,
                                                                      monkeypatch):
    from sb3_essgg.experiments.extend import extension_problem
    from sb3_essgg.experiments.specs import RunSpec

    spec = next(r for r in ablation.plan(ablation.load_preset(str(preset)))[0])
    base = {"timesteps": 200, "seed": 0, "hyperparams": {"learning_rate": 1e-4}}
    (tmp_path / "settings.json").write_text(json.dumps({"settings": base, "hash": "h"}))

    def new(**changes):
        monkeypatch.setattr(RunSpec, "train_settings", lambda self: {**base, **changes})
        return extension_problem(spec, tmp_path)

    assert new(timesteps=400) is None
    assert "other than timesteps differ (seed)" in new(timesteps=400, seed=1)
    assert "more timesteps than the 200" in new(timesteps=200)
    lin = {"learning_rate": "lin_3e-4"}
    (tmp_path / "settings.json").write_text(json.dumps(
        {"settings": {**base, "hyperparams": lin}, "hash": "h"}))
    assert "learning_rate follow a schedule" in new(timesteps=400, hyperparams=lin)
    assert "no settings.json" in extension_problem(spec, tmp_path / "nothing")


def test_run_folder_without_recorded_settings_is_refused(tmp_path, preset):
    out = tmp_path / "out"
    legacy = out / "runs" / RUN
    legacy.mkdir(parents=True)
    (legacy / "progress.json").write_text('{"segments": []}')  # training, settings unknown
    with pytest.raises(SystemExit, match=rf"'{legacy}' holds training whose settings were "
                                         "not recorded"):
        run_main(out, preset)
    assert not (out / "invocations.jsonl").exists()  # refused before anything is recorded


def test_short_corrupt_or_missing_tables_are_recomputed(tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    short = out / "runs" / RUN / "eval" / "test_agent.csv"
    read_table(short).head(1).to_csv(short, index=False)  # right hash, 1 of 2 episodes
    corrupt = out / "runs" / RUN / "eval" / "train_agent.csv"
    corrupt.write_bytes(b'episode,"scene\n\xff')
    missing = out / "baselines" / "baselines-every_step-s0" / "test_oracle.csv"
    missing.unlink()
    with pytest.warns(UserWarning) as warned:
        status = _status(run_main(out, preset))
    assert status == {RUN: "done", "baselines-every_step-s0": "done"}
    messages = sorted(str(w.message) for w in warned if "recomputing" in str(w.message))
    assert len(messages) == 2
    assert messages[0].startswith(f"recomputing {short}: has 1 of 2 episodes")
    assert messages[1].startswith(f"recomputing {corrupt}: episode table '{corrupt}' is "
                                  "truncated or corrupt")
    assert all(len(read_table(p)) == 2 for p in (short, corrupt, missing))
    assert inventory(out).problems == []


def test_other_evaluation_settings_recompute_the_tables_and_keep_the_training(
        tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    three = ablation.load_preset(str(preset))
    three["eval"]["episodes"] = 3  # evaluation settings only: the training is reused
    (tmp_path / "three.yml").write_text(json.dumps(three))
    with pytest.warns(UserWarning, match="computed with other settings"):
        status = _status(run_main(out, tmp_path / "three.yml"))
    assert status == {RUN: "done", "baselines-every_step-s0": "done"}
    assert len(read_table(out / "runs" / RUN / "eval" / "test_agent.csv")) == 3
    progress = json.loads((out / "runs" / RUN / "progress.json").read_text())
    assert len(progress["segments"]) == 1  # not trained again


def test_duplicate_seeds_and_agents_are_refused_before_anything_runs(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(SystemExit, match=r"with --seeds: seeds: 0 given more than once; "
                                         r"expected distinct integer seeds"):
        ablation.main(["--preset", "smoke", "--seeds", "0", "0", "--workers", "2",
                       "--out", str(out)])
    assert not out.exists()
    bad = tmp_path / "twice.yml"
    bad.write_text("agents: [a2c_lstm, reinforce_lstm, a2c_lstm]\nseeds: [0]\ntimesteps: 10\n")
    with pytest.raises(PresetError, match=rf"preset file '{bad}': agents: 'a2c_lstm' given "
                                          "more than once"):
        ablation.load_preset(str(bad))


@pytest.mark.parametrize(("body", "message"), [
    ("agents: a2c_lstm", r"agents: 'a2c_lstm' is a string; expected a list of agent names, "
                         r"e.g. \[a2c_lstm\]"),
    ("timesteps: 1e3", r"timesteps: '1e3' is a string \(YAML reads 1e3 as text: write the "
                       r"digits, e.g. 1000\); expected an integer ≥ 1"),
    ("timesteps: 1000.0", r"timesteps: 1000.0 is a float \(write 1000\)"),
    ("timesteps: true", "timesteps: True is a boolean"),
    ("timesteps: many", "timesteps: 'many' is a string; expected an integer ≥ 1"),
    ("seeds: [0, [1]", "not valid YAML .*line 2"),
    ("seeds: [0, -1]", r"seeds\[1\]: -1; expected an integer ≥ 0"),
    ("eval: {episodes: 0}", "eval.episodes: 0; expected an integer ≥ 1"),
    ("eval: {splits: [train, val]}", r"eval.splits\[1\]: 'val'; expected one of \['all', "
                                     r"'test', 'test-d4', 'train', 'train-d4'\]"),
    ("eval: {episode: 3}", r"unknown keys \['eval.episode'\]; allowed: \['curve_episodes', "
                           r"'deterministic', 'episodes'"),
    ("eval: {deterministic: 1}", "eval.deterministic: 1 is an integer; expected true or false"),
    ("agents: [ppo_gru]", r"agents: unknown agent 'ppo_gru': expected a registry agent"),
    ("visibility_update: [sometimes]", r"visibility_update\[0\]: 'sometimes'; expected one of"),
])
def test_preset_schema_errors_name_the_key_and_what_was_expected(tmp_path, body, message):
    base = {"agents": "agents: [a2c_lstm]", "seeds": "seeds: [0]", "timesteps": "timesteps: 10"}
    base[body.split(":")[0]] = body
    path = tmp_path / "p.yml"
    path.write_text("\n".join(base.values()) + "\n")
    with pytest.raises(PresetError, match=f"(?s)preset file '{path}'(: | is ){message}"):
        ablation.load_preset(str(path))


def test_corrupt_run_records_name_the_file_and_the_fix(tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    spec = next(r for r in ablation.plan(ablation.load_preset(str(preset)))[0]
                if r.run_id == RUN)
    run_dir = out / "runs" / RUN
    (run_dir / "result.json").write_text('{"run": "a2c')
    with pytest.raises(CorruptFileError, match=rf"run record '{run_dir}/result.json' is "
                                               r"truncated or corrupt \(JSONDecodeError.*delete "
                                               r"it and rerun"):
        runs.execute(spec, out)
    (run_dir / "result.json").unlink()
    (run_dir / "progress.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(CorruptFileError, match=rf"training progress record '{run_dir}/"
                                               r"progress.json' .*UnicodeDecodeError.*delete the "
                                               "run folder"):
        runs.execute(spec, out)


def test_corrupt_or_missing_table_is_named_in_the_report(tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    baselines = out / "baselines" / "baselines-every_step-s0"
    (baselines / "test_oracle.csv").unlink()
    (out / "runs" / RUN / "eval" / "train_agent.csv").write_bytes(b'episode,"scene\n\xff')
    inv = inventory(out)
    assert len(inv.problems) == 2
    assert any(f"'{baselines}/test_oracle.csv' left out: missing" in p for p in inv.problems)
    assert any("train_agent.csv' is truncated or corrupt" in p for p in inv.problems)
    text = Path(write_report(out)).read_text()
    assert "## Left out of this report" in text and "test_oracle.csv" in text
    results = pd.read_csv(out / "report" / "results.csv")
    oracle_splits = results.query("who == 'oracle'")["split"].tolist()
    assert "test" not in oracle_splits and "train" in oracle_splits  # only test was left out
    assert sorted(results.query("who == 'a2c_lstm'")["split"]) == [
        "test", "test-d4", "train (training episodes)"]  # the corrupt train table left out


def test_report_leaves_out_a_run_finished_with_other_settings_than_planned(
        tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    record = out / "runs" / RUN / "result.json"
    res = json.loads(record.read_text())
    record.write_text(json.dumps({**res, "hash": "0" * 64}))
    problems = inventory(out).problems
    assert len(problems) == 1 and "finished with other settings (hash 000000000000)" in \
        problems[0]
    assert [r["run"] for r in inventory(out).runs] == []


def test_each_invocation_appends_its_record(tmp_path, preset, no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    run_main(out, preset, "--seeds", "3")
    first, second = read_invocations(out)
    assert first["argv"] == ["--preset", str(preset), *ONE, "--out", str(out)]
    assert first["seeds"] == [0]
    assert second["seeds"] == [3] and second["preset"]["seeds"] == [3]
    assert set(second["plan"]) == {"a2c_lstm-every_step-s3", "baselines-every_step-s3"}
    assert second["hash"] == settings_hash(second["plan"]) != first["hash"]
    assert first["time"] <= second["time"] and first["preset_name"] == str(preset)
    assert not (out / "preset.json").exists()
    recorded = json.loads((out / "runs" / RUN / "result.json").read_text())["hash"]
    assert first["plan"][RUN] == recorded


def test_an_invocation_after_a_torn_log_line_keeps_its_own_record(tmp_path, preset,
                                                                  no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    log = out / "invocations.jsonl"
    log.write_bytes(log.read_bytes()[:-20])  # killed mid-append
    torn = log.read_bytes()
    run_main(out, preset, "--seeds", "3")
    assert log.read_bytes().startswith(torn + b"\n")  # the torn line kept as it was
    with pytest.warns(UserWarning, match=rf"invocation log '{log}' line 1 is torn or corrupt"):
        (record,) = read_invocations(out)
    assert record["seeds"] == [3]


@pytest.mark.parametrize("log", ["missing", "empty"])
def test_a_report_without_invocation_records_says_provenance_unknown(tmp_path, preset,
                                                                     no_training, capsys, log):
    out = tmp_path / "out"
    run_main(out, preset)
    write_report(out)
    results = (out / "report" / "results.csv").read_bytes()
    path = out / "invocations.jsonl"
    path.unlink() if log == "missing" else path.write_bytes(b"")
    capsys.readouterr()
    write_report(out)
    state = "is missing" if log == "missing" else "holds no readable record"
    warning = f"warning: invocation log '{path}' {state}: provenance unknown"
    assert [line for line in capsys.readouterr().err.splitlines()
            if "invocation log" in line][0].startswith(warning)
    assert f"invocation log '{path}' {state}: provenance unknown" in \
        (out / "report" / "report.md").read_text()
    manifest = json.loads((out / "report" / "manifest.json").read_text())
    assert manifest["commit"] == manifest["preset"] == "provenance unknown"
    assert manifest["last_invocation"] == manifest["first_invocation"] == "provenance unknown"
    assert manifest["commands"] == [] and manifest["commits"] == []
    assert (out / "report" / "results.csv").read_bytes() == results  # no run lost


def test_a_torn_last_monitor_row_is_left_out_of_the_training_log(tmp_path, preset,
                                                                 no_training):
    out = tmp_path / "out"
    run_main(out, preset)
    run_dir = out / "runs" / RUN
    whole = segments.train_log(run_dir)
    (monitor,) = run_dir.glob("logs/*/*/0.monitor.csv")
    monitor.write_bytes(monitor.read_bytes()[:-3])
    with pytest.warns(UserWarning, match=rf"Monitor CSV '{monitor}' line \d+: the last row is "
                                         "torn"):
        log = segments.train_log(run_dir)
    pd.testing.assert_frame_equal(log, whole.iloc[:-1])


def test_report_writes_its_manifest_and_prints_the_verdicts(tmp_path, preset, no_training,
                                                            capsys):
    out = tmp_path / "out"
    run_main(out, preset)
    run_main(out, preset, "--seeds", "3")
    capsys.readouterr()
    report.main([str(out)])
    printed = capsys.readouterr().out
    manifest = json.loads((out / "report" / "manifest.json").read_text())
    first, second = read_invocations(out)
    assert manifest["commands"] == [
        "python -m sb3_essgg.experiments.ablation " + " ".join(r["argv"]) for r in (first, second)]
    assert manifest["report_command"] == f"python -m sb3_essgg.experiments.report {out}"
    assert manifest["seeds"] == [0, 3] and manifest["preset"] == second["preset"]
    assert manifest["commit"] == second["commit"]
    assert manifest["last_invocation"] == second["time"]
    assert manifest["machine"]["cpu_count"] >= 1
    assert manifest["machine"]["worker_torch_threads"] == 1  # what every run is given
    verdicts = pd.read_csv(out / "report" / "verdicts.csv")
    assert len(verdicts) > 0
    for row in verdicts.itertuples():
        assert f"{row.agent} on {row.split} ({row.visibility_update}) vs {row.versus}: " \
               f"{row.diff:+.3f}" in printed


def test_visibility_is_part_of_every_identity_and_labels_the_report(tmp_path, preset,
                                                                    no_training):
    """The recorded values are their own runs (``-vrec``), baselines and report rule; a record
    without ``visibility`` (made before the thesis default) is labelled as recorded."""
    body = json.loads(preset.read_text())
    body["visibility"] = "recorded"
    recorded = tmp_path / "recorded.yml"
    recorded.write_text(json.dumps(body))
    out = tmp_path / "out"
    run_main(out, preset)
    results = run_main(out, recorded)
    assert _status(results) == {"a2c_lstm-every_step-vrec-s0": "done",
                                "baselines-every_step-vrec-s0": "done"}  # nothing reused
    thesis = json.loads((out / "runs" / RUN / "result.json").read_text())
    other = json.loads((out / "runs" / "a2c_lstm-every_step-vrec-s0" / "result.json")
                       .read_text())
    assert thesis["settings"]["train"]["hyperparams"]["env_kwargs"]["visibility"] == "thesis"
    assert other["settings"]["train"]["hyperparams"]["env_kwargs"]["visibility"] == "recorded"
    assert thesis["hash"] != other["hash"]
    write_report(out)
    text = (out / "report" / "report.md").read_text()
    assert "## test, visibility_update=every_step-vrec\n" in text
    assert "## test, visibility_update=every_step\n" in text and report.VISIBILITY_NOTE in text
    assert "training_every_step-vrec.png" in text  # training curves not mixed either
    assert report.rule_of({"visibility_update": "every_step"}) == "every_step-vrec"


def test_episode_budget_ends_the_run_when_its_episodes_are_trained(tmp_path, preset,
                                                                    no_training):
    """``episodes``: the run is complete once that many training episodes ended within its
    checkpoint's steps (the stand-in trains 10-step episodes), even short of ``timesteps``; the
    zoo config's callbacks end with the segment's remaining budget."""
    body = json.loads(preset.read_text())
    body.update(episodes=5, timesteps=400)
    path = tmp_path / "budget.yml"
    path.write_text(json.dumps(body))
    out = tmp_path / "out"
    assert _status(run_main(out, path))[RUN] == "done"
    conf = (out / "runs" / RUN / "conf.py").read_text()
    assert "with_episode_budget(" in conf and conf.rstrip().endswith(", 5)}")
    result = json.loads((out / "runs" / RUN / "result.json").read_text())
    assert result["settings"]["train"]["episodes"] == 5
    assert runs.trained_episodes(out / "runs" / RUN, result["steps"]) >= 5
    assert "episodes" not in ablation.plan(ablation.load_preset(preset))[0][0].train_settings()
