"""sb3_essgg.io: atomic writes leave the old file on failure; npz schemas name what is wrong."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from sb3_essgg.io import (
    NpzSchema,
    append_line,
    atomic_open,
    atomic_savez,
    atomic_write_json,
    atomic_write_text,
    read_jsonl,
)


def test_interrupted_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "report.md"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_open(target, "w") as fh:
        fh.write("half of the new")
        raise RuntimeError("killed mid-write")
    assert target.read_text() == "old"
    assert os.listdir(target.parent) == ["report.md"]


def test_temporary_name_holds_the_pid_and_sits_beside_the_target(tmp_path):
    target = tmp_path / "a.json"
    with atomic_open(target, "w") as fh:
        names = os.listdir(tmp_path)
        assert names == [f".a.json.{os.getpid()}.tmp"]
        fh.write("{}")
    atomic_write_json(target, {"x": 1})
    assert target.read_text() == '{\n  "x": 1\n}\n'
    with pytest.raises(ValueError, match="mode='a'"):
        with atomic_open(target, "a"):
            pass


class _Err(ValueError):
    pass


SCHEMA = NpzSchema("thing file", 2, {"values": ("f", 1), "name": ("U", 0)}, _Err,
                   regenerate="make it again", finite=("values",))


def _write(path, **arrays):
    return atomic_savez(path, {"format_version": np.array(2), "values": np.zeros(3),
                               "name": np.array("x"), **arrays})


def test_schema_accepts_a_valid_file(tmp_path):
    arrays = SCHEMA.load(_write(tmp_path / "ok.npz"))
    assert arrays["values"].shape == (3,) and str(arrays["name"]) == "x"


@pytest.mark.parametrize(("arrays", "message"), [
    ({"values": np.array([0.0, np.nan])}, "field 'values' holds 1 NaN or infinite values"),
    ({"values": np.zeros((2, 2))}, "field 'values' has dtype float64 and 2 dimensions"),
    ({"format_version": np.array(1)}, "'format_version' is 1, this sb3_essgg reads version 2; "
                                      "make it again"),
])
def test_schema_names_the_file_and_field(tmp_path, arrays, message):
    path = _write(tmp_path / "bad.npz", **arrays)
    with pytest.raises(_Err, match="thing file '.*bad.npz'") as err:
        SCHEMA.load(path)
    assert message in str(err.value)


def test_schema_missing_empty_and_truncated_files(tmp_path):
    with pytest.raises(_Err, match="does not exist"):
        SCHEMA.load(tmp_path / "nothing.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(_Err, match="truncated or corrupt"):
        SCHEMA.load(tmp_path / "empty.npz")
    data = _write(tmp_path / "full.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(_Err, match="truncated or corrupt"):
        SCHEMA.load(tmp_path / "cut.npz")
    atomic_savez(tmp_path / "nofield.npz", {"format_version": np.array(2)})
    with pytest.raises(_Err, match="missing field 'values'"):
        SCHEMA.load(tmp_path / "nofield.npz")


def test_fresh_dir_never_names_a_folder_with_files(tmp_path):
    from sb3_essgg.io import fresh_dir

    out = tmp_path / "eval"
    assert fresh_dir(out) == out  # missing
    out.mkdir()
    assert fresh_dir(out) == out  # empty
    (out / "metrics.json").write_text("{}")
    assert fresh_dir(out) == tmp_path / "eval-2"
    (tmp_path / "eval-2").mkdir()
    (tmp_path / "eval-2" / "x").write_text("")
    (tmp_path / "eval-3").write_text("a file, not a folder")
    assert fresh_dir(out) == tmp_path / "eval-4"


def test_an_append_after_a_torn_line_starts_a_fresh_line_and_readers_skip_the_torn_one(
        tmp_path):
    log = tmp_path / "log.jsonl"
    append_line(log, json.dumps({"n": 1}))
    append_line(log, json.dumps({"n": 2}))
    whole = log.read_bytes()
    log.write_bytes(whole[:-5])  # the second record cut mid-line
    torn = log.read_bytes()
    append_line(log, json.dumps({"n": 3}))
    assert log.read_bytes() == torn + b'\n{"n": 3}\n'  # nothing before it rewritten or glued
    with pytest.warns(UserWarning) as caught:
        records = read_jsonl(log, "test log")
    assert records == [{"n": 1}, {"n": 3}]
    assert [str(w.message).split(" (")[0] for w in caught] == [
        f"test log '{log}' line 2 is torn or corrupt"]
    assert "skipped, the other records are kept" in str(caught[0].message)
    with pytest.raises(ValueError, match="a record is one line"):
        append_line(log, "a\nb")
    assert log.read_bytes() == torn + b'\n{"n": 3}\n'
