"""An archive (experiments/archive.py) keeps what the report reads and nothing it does not:
the report of an archive equals the experiment's, and archives of two folders merge."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from runner_standin import RUN, run_main

from sb3_essgg.experiments import archive
from sb3_essgg.experiments.report import write_report
from sb3_essgg.io import read_text


def _tables(folder):
    report = folder / "report"
    return {name: pd.read_csv(report / name) for name in ("results.csv", "verdicts.csv")}


def test_report_of_an_archive_equals_the_experiments_and_has_no_checkpoints(
        tmp_path, preset, no_training):
    out, dest = tmp_path / "out", tmp_path / "archive"
    run_main(out, preset)
    run_main(out, preset, "--seeds", "3")
    write_report(out)
    assert list(out.rglob("*.zip"))  # the stand-in's checkpoints, which the archive drops
    done = archive.main([str(out), str(dest)])
    assert sorted(done["copied"]) == sorted(
        f"{kind}/{p.name}" for kind in ("runs", "baselines") for p in (out / kind).iterdir())
    assert not list(dest.rglob("*.zip"))
    for path in dest.rglob("*"):  # the experiment's path is written OUT: readable elsewhere
        assert path.suffix == ".png" or not path.is_file() or str(out) not in read_text(path)
    tables = [p.relative_to(dest) for p in dest.rglob("*.csv*")]
    assert tables and all(p.name.endswith(".csv.gz") for p in tables)  # kept compressed
    assert {p.with_suffix("") for p in tables} == {p.relative_to(out) for p in out.rglob("*.csv")
                                                   if "report" not in p.parts}
    write_report(dest)
    for name, table in _tables(out).items():
        pd.testing.assert_frame_equal(_tables(dest)[name], table, obj=name)
    assert (dest / "invocations.jsonl").read_text() == \
        (out / "invocations.jsonl").read_text().replace(str(out), "OUT")


def test_archives_of_two_folders_merge_and_unfinished_runs_stay_out(tmp_path, preset,
                                                                    no_training, capsys):
    first, second, dest = tmp_path / "a", tmp_path / "b", tmp_path / "archive"
    run_main(first, preset)
    run_main(second, preset, "--seeds", "3")
    unfinished = second / "runs" / RUN.replace("-s0", "-s7")
    unfinished.mkdir()
    archive.main([str(first), str(dest)])
    archive.main([str(first), str(dest)])  # again: replaced, the log not doubled
    done = archive.main([str(second), str(dest)])
    assert done["unfinished"] == [f"runs/{unfinished.name}"]
    assert f"not finished, left out: runs/{unfinished.name}" in capsys.readouterr().err
    assert not (dest / "runs" / unfinished.name).exists()
    lines = (dest / "invocations.jsonl").read_text().splitlines()
    assert [json.loads(line)["seeds"] for line in lines] == [[0], [3]]
    write_report(dest)
    seeds = set(pd.read_csv(dest / "report" / "results.csv")["seed"])
    assert seeds == {0, 3}


def test_archive_refuses_a_folder_that_is_no_experiment(tmp_path):
    with pytest.raises(FileNotFoundError, match="no invocations.jsonl: not an experiment"):
        archive.archive(tmp_path, tmp_path / "archive")


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_archive_never_replaces_a_run_with_other_settings(tmp_path, preset, no_training):
    out, dest = tmp_path / "out", tmp_path / "archive"
    run_main(out, preset)
    archive.main([str(out), str(dest)])
    before = _snapshot(dest)
    record = out / "runs" / RUN / "result.json"
    result = json.loads(record.read_text())
    old_hash, result["hash"] = result["hash"], "f" * 64  # the run trained on since, say
    record.write_text(json.dumps(result))
    with pytest.raises(archive.RunSettingsError) as err:
        archive.main([str(out), str(dest)])
    message = str(err.value)
    assert "\n" not in message
    for part in (f"runs/{RUN}", old_hash[:12], "f" * 12, "nothing was copied",
                 "archive into another folder", "--replace"):
        assert part in message
    assert _snapshot(dest) == before  # byte-identical: nothing replaced, nothing merged
    done = archive.main([str(out), str(dest), "--replace"])
    assert done["moved"] == [f"replaced/runs-{RUN}-1"]
    kept = dest / "replaced" / f"runs-{RUN}-1"
    assert json.loads((kept / "result.json").read_text())["hash"] == old_hash
    assert json.loads((dest / "runs" / RUN / "result.json").read_text())["hash"] == "f" * 64
    archive.main([str(out), str(dest)])  # same settings again: replaced as before, no refusal


def test_tensorboard_scalars_are_archived_as_one_table(tmp_path):
    """The archive leaves the event files out and keeps their scalars (what the report's
    entropy plot reads) as scalars.csv.gz, which the report reads the same way."""
    from stable_baselines3.common.logger import configure

    from sb3_essgg.experiments import scalars

    run = tmp_path / "runs" / "r"
    logger = configure(str(run / "tb" / "ESSGG-v0" / "A2C_1"), ["tensorboard"])
    for step in (10, 20):
        logger.record("train/entropy", step / 10)
        logger.dump(step)
    logger.close()
    table = scalars.run_scalars(run)
    rows = table[table["tag"] == "train/entropy"]
    assert rows[["step", "value"]].values.tolist() == [[10, 1.0], [20, 2.0]]
    assert set(rows["log"]) == {"ESSGG-v0/A2C_1"}
    dst = tmp_path / "archived"
    dst.mkdir()
    assert scalars.write_scalars(run, dst) and not list(dst.rglob("events.out.tfevents.*"))
    again = scalars.run_scalars(dst)
    keys = ["log", "tag", "step"]
    assert again[keys].values.tolist() == table[keys].values.tolist()
    assert again["value"].tolist() == pytest.approx(table["value"].tolist())
    events = next(run.rglob("events.out.tfevents.*")).name
    assert archive._left_out("tb", [events, "0.monitor.csv"]) == {events}
    kept = archive._left_out("eval/test_agent", ["episode_0.png", "episode_1.png"])
    assert kept == {"episode_1.png"}  # the report shows episode 0 only
    assert scalars.run_scalars(tmp_path / "nothing").empty
