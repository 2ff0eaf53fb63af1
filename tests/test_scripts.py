"""The console scripts' error boundary (sb3_essgg.scripts.run_command): a user's error is one
``error: …`` line on stderr and exit status 1, no traceback; bugs keep theirs, and so does
everything under --debug or ESSGG_DEBUG=1. Called in-process (no subprocess)."""

from __future__ import annotations

import sys

import pytest

from sb3_essgg import scripts
from sb3_essgg.io import CorruptFileError


def _exit(entry, capsys) -> tuple[int, list[str]]:
    with pytest.raises(SystemExit) as done:
        entry()
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return done.value.code, err.strip().splitlines()


def test_a_user_error_of_a_command_is_one_line_and_exit_status_1(
        tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("ESSGG_DEBUG", raising=False)
    out, dest = tmp_path / "out", tmp_path / "dest"
    out.mkdir()
    monkeypatch.setattr(sys, "argv", ["essgg", "archive", str(out), str(dest)])
    code, err = _exit(scripts.essgg, capsys)
    assert code == 1
    assert err == [f"error: {out}: no invocations.jsonl: not an experiment folder of the "
                   "ablation runner (python -m sb3_essgg.experiments.ablation --out)"]
    assert not dest.exists()  # nothing written
    monkeypatch.setattr(sys, "argv", ["essgg", "optimal-length", "--rho", "nan"])
    code, err = _exit(scripts.essgg, capsys)  # usage errors keep argparse's status
    assert code == 2 and err[-1].endswith("error: argument --rho: 'nan': expected a finite "
                                          "number ≥ 0")


@pytest.mark.parametrize("error", [CorruptFileError("result.json 'x' is corrupt; delete it"),
                                   FileNotFoundError("scene file 'y' does not exist"),
                                   PermissionError("--out 'z' is not writable")])
def test_the_projects_error_types_print_their_message(error, capsys, monkeypatch):
    monkeypatch.delenv("ESSGG_DEBUG", raising=False)

    def entry():
        raise error

    code, err = _exit(lambda: scripts.run_command(entry), capsys)
    assert code == 1 and err == [f"error: {error}"]


def test_bugs_and_debug_keep_the_traceback(capsys, monkeypatch):
    monkeypatch.delenv("ESSGG_DEBUG", raising=False)

    def bug():
        raise KeyError("a bug")

    with pytest.raises(KeyError, match="a bug"):  # not a user's error: left to the traceback
        scripts.run_command(bug)

    def user():
        assert "--debug" not in sys.argv  # removed before the command parses its flags
        raise CorruptFileError("bad file")

    monkeypatch.setattr(sys, "argv", ["essgg-report", "--debug", "out"])
    with pytest.raises(CorruptFileError, match="bad file"):
        scripts.run_command(user)
    assert sys.argv == ["essgg-report", "out"]
    monkeypatch.setenv("ESSGG_DEBUG", "1")
    with pytest.raises(CorruptFileError, match="bad file"):
        scripts.run_command(user)
    assert capsys.readouterr().err == ""


def test_one_essgg_command_dispatches_to_every_tool(capsys, monkeypatch):
    monkeypatch.delenv("ESSGG_DEBUG", raising=False)
    monkeypatch.setattr(sys, "argv", ["essgg", "--help"])
    scripts.essgg()
    listed = capsys.readouterr().out
    assert all(f"  {name} " in listed for name in scripts.COMMANDS)
    monkeypatch.setattr(sys, "argv", ["essgg", "trian"])
    code, err = _exit(scripts.essgg, capsys)
    assert code == 2 and err[-1] == "error: unknown command 'trian'"
    monkeypatch.setattr(sys, "argv", ["essgg", "optimal-length", "--rho", "nan"])
    code, err = _exit(scripts.essgg, capsys)  # the command's own parser, its own messages
    assert code == 2 and err[-1].endswith("error: argument --rho: 'nan': expected a finite "
                                          "number ≥ 0")
    seen = []
    monkeypatch.setattr(scripts, "_command", lambda name: seen.append((name, sys.argv[1:])))
    monkeypatch.setattr(sys, "argv", ["essgg", "tune", "--algo", "a2c"])
    scripts.essgg()
    monkeypatch.setattr(sys, "argv", ["essgg", "run", "--preset", "smoke"])
    scripts.essgg()
    assert seen == [("tune", ["-optimize", "--algo", "a2c"]), ("run", ["--preset", "smoke"])]
