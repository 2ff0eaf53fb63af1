"""The README is a user's guide: short, and every command it shows parses.

Each ``python …`` / ``essgg-…`` line of the README's ``bash`` blocks is run in-process up to its
argument parsing: ``argparse.ArgumentParser.parse_args`` parses for real (types, choices,
required flags, unknown flags) and then stops the command, so nothing trains. Commands whose
module or script does not exist, or whose flags are wrong, fail here.
"""

from __future__ import annotations

import argparse
import importlib
import re
import runpy
import shlex
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 300
#: Words a user's guide does not contain (a diary of the work, the build machine's paths).
FORBIDDEN = [r"\bissue \d+", r"\bI\b(?! ?/ ?O)", r"/work/", r"/root/", r"\bsession\b",
             r"load average", r"\bI would\b"]


class _Parsed(Exception):
    """Raised by the patched ``parse_args`` once the command line parsed."""


def _bash_commands(text: str) -> list[str]:
    """The command lines of the ``bash`` blocks that run this project's code."""
    commands, in_bash, pending = [], False, ""
    for line in text.splitlines():
        if line.startswith("```"):
            in_bash = line.strip() == "```bash"
            continue
        if not in_bash:
            continue
        line = pending + line.split(" # ")[0].rstrip()
        if line.endswith("\\"):
            pending = line[:-1] + " "
            continue
        pending = ""
        for part in re.split(r"\s*&&\s*", line.strip()):
            words = shlex.split(part)
            while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
                words = words[1:]  # OMP_NUM_THREADS=1 …
            if words and (words[0].endswith("python") or words[0].startswith("essgg")):
                commands.append(shlex.join(words))
    return commands


def _entry_points() -> dict[str, str]:
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    return dict(scripts)


def _run_until_parsed(words: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Run the command of ``words`` in this process until its ``parse_args`` returns."""
    real_parse_args = argparse.ArgumentParser.parse_args

    def parse_and_stop(self, args=None, namespace=None):
        real_parse_args(self, args, namespace)  # errors exit 2 here, with argparse's message
        raise _Parsed

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_and_stop)
    if words[0].startswith("essgg"):
        target = _entry_points().get(words[0])
        assert target, f"{words[0]}: not a console script of pyproject.toml"
        module, func = target.split(":")
        monkeypatch.setattr(sys, "argv", words)
        call = getattr(importlib.import_module(module), func)
    elif words[1] == "-m":
        monkeypatch.setattr(sys, "argv", [words[2], *words[3:]])
        def call():
            runpy.run_module(words[2], run_name="__main__", alter_sys=True)
    else:
        script = ROOT / words[1]
        assert script.is_file(), f"{words[1]}: no such script"
        monkeypatch.setattr(sys, "argv", [str(script), *words[2:]])
        def call():
            runpy.run_path(str(script), run_name="__main__")
    with pytest.raises(_Parsed):
        call()


def test_readme_is_a_short_users_guide_with_its_sections() -> None:
    text = README.read_text()
    assert len(text.splitlines()) <= MAX_LINES, "README.md: keep it a user's guide (≤ 300 lines)"
    for section in ("Install", "Training", "Evaluation", "Reproducing", "Results",
                    "Failure modes", "Layout"):
        assert re.search(rf"^## {section}", text, re.M), f"README.md: no '## {section}' section"


@pytest.mark.parametrize("page", [README.name, *(str(p.relative_to(ROOT)) for p in sorted(
    [*ROOT.glob("docs/*.md"), *ROOT.glob("results/*/README.md")]))])
def test_guides_speak_of_the_project_only(page: str) -> None:
    text = (ROOT / page).read_text()
    for pattern in FORBIDDEN:
        hit = re.search(pattern, text)
        assert hit is None, f"{page} contains {hit.group(0)!r} ({pattern})"
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        if not link.startswith("http"):
            assert ((ROOT / page).parent / link).exists(), f"{page} links to missing {link}"


def test_readme_shows_the_commands_a_user_needs() -> None:
    commands = _bash_commands(README.read_text())
    assert any("pytest" in c for c in commands), "the test command"
    assert any("train.py" in c for c in commands), "training through the zoo"
    assert any("sb3_essgg.experiments.ablation" in c for c in commands), "reproducing"


@pytest.mark.parametrize("command", [c for c in _bash_commands(README.read_text())
                                     if "pytest" not in c])
def test_readme_command_parses(command: str, monkeypatch: pytest.MonkeyPatch,
                               tmp_path: Path) -> None:
    monkeypatch.chdir(ROOT)
    _run_until_parsed(shlex.split(command), monkeypatch)


def test_readme_registry_table_is_the_registry() -> None:
    from sb3_essgg.zoo.registry import AGENTS

    rows = re.findall(r"^\| `([a-z0-9_]+)` \| ([a-z0-9_]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$",
                      README.read_text(), re.M)
    assert len(AGENTS) <= 15
    assert [(name, algo, what) for name, algo, what, _, _ in rows] == [
        (n, s.algo, s.summary) for n, s in AGENTS.items()]
    for (name, _, _, _, report), spec in zip(rows, AGENTS.values(), strict=True):
        assert report == (f"[{Path(spec.report).name}]({spec.report}/README.md)"
                          if spec.report else "—"), name
        if spec.report:
            assert (ROOT / spec.report / "README.md").is_file(), name
