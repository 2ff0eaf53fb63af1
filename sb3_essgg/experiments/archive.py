"""Keep what a report is made of, without the checkpoints, so that it can be remade later.

``python -m sb3_essgg.experiments.archive OUT DEST`` copies the finished runs
(``runs/*/result.json``) and baselines (``baselines/*/done.json``) of the experiment folder
``OUT`` into ``DEST`` without their model files (``*.zip``, ``*.pkl``, ``*.pt``: SB3
checkpoints, VecNormalize statistics, torch saves) and the zoo's printout and command line
(``train.log``, ``command.txt``), and merges ``OUT``'s ``invocations.jsonl`` into ``DEST``'s
(its lines not yet there, appended in order, so a later invocation still wins). In the text
records the absolute path of ``OUT`` is written ``OUT``: an archive is read on other machines.
What is left is what :mod:`.report` reads: the evaluation tables and the Monitor CSVs
(gzip-compressed, ``*.csv.gz``: every reader takes either), the settings and result records,
the first trajectory image of each evaluation, and the TensorBoard scalars as one table
(``scalars.csv.gz``, :mod:`.scalars`) instead of the event files. Then
``python -m sb3_essgg.experiments.report DEST`` writes the same report as for ``OUT``, and
archives of several folders (other seeds, other machines) merge into one report.

Unfinished runs are not copied: without their checkpoints they could not resume (they are
listed, to rerun in ``OUT``). A folder already in ``DEST`` with the same settings hash (of its
``result.json`` / ``done.json``) is replaced whole, through a temporary copy and renames, so an
interrupted archive leaves each folder old or new, never half. One with another settings hash
(e.g. the run was extended since) is never replaced: the archive refuses before copying
anything, naming each such folder and both hashes, unless ``--replace``, which first moves the
archived folder to ``DEST/replaced/<kind>-<name>-<n>/`` (both are kept; the report reads
``runs/`` and ``baselines/`` only).
"""

from __future__ import annotations

import argparse
import gzip
import shutil
import sys
from pathlib import Path

from sb3_essgg.experiments.invocations import FILE
from sb3_essgg.experiments.scalars import write_scalars
from sb3_essgg.experiments.specs import RunSettingsError
from sb3_essgg.io import GZ, atomic_write_bytes, atomic_write_text, read_json
from sb3_essgg.scripts import run_command

#: Suffixes and names of the files an archive leaves out: what the report never reads.
MODEL_SUFFIXES = (".zip", ".pkl", ".pt", ".pth")
LEFT_OUT = ("train.log", "command.txt")
#: TensorBoard event files: their scalars are kept as one table (:mod:`.scalars`).
EVENTS = "events.out.tfevents."
#: The one trajectory image of an evaluation the report shows (``eval/<split>_<who>/``).
KEPT_TRAJECTORY = "episode_0.png"
#: Text records in which the experiment folder's path is written ``OUT``.
TEXT_SUFFIXES = (".json", ".jsonl", ".yml", ".yaml", ".py", ".txt")
#: (folder of ``OUT``, the record that says a folder in it is finished)
FINISHED = (("runs", "result.json"), ("baselines", "done.json"))


def _left_out(folder: str, names: list[str]) -> set[str]:
    return {n for n in names if n.endswith(MODEL_SUFFIXES) or n in LEFT_OUT
            or n.startswith(EVENTS) or (n.startswith("episode_") and n.endswith(".png")
                                        and n != KEPT_TRAJECTORY)}


def compress_tables(folder: Path) -> int:
    """gzip every CSV table under ``folder`` in place (``x.csv`` → ``x.csv.gz``, which every
    reader finds: :func:`sb3_essgg.io.stored`); the number compressed."""
    tables = sorted(p for p in folder.rglob("*.csv") if p.is_file())
    for path in tables:
        atomic_write_bytes(path.with_name(path.name + GZ),
                           gzip.compress(path.read_bytes(), mtime=0))
        path.unlink()
    return len(tables)


def _redacted(text: str, out: Path) -> str:
    """``text`` with ``out``'s absolute path (as given and with links resolved) written OUT."""
    for prefix in sorted({str(out.absolute()), str(out.resolve())}, key=len, reverse=True):
        text = text.replace(prefix, "OUT")
    return text


def _redact(folder: Path, out: Path) -> None:
    """Write ``out``'s absolute path as ``OUT`` in the text records under ``folder``."""
    for path in folder.rglob("*"):
        if path.is_file() and path.suffix in TEXT_SUFFIXES:
            text = path.read_text()
            redacted = _redacted(text, out)
            if redacted != text:
                path.write_text(redacted)


def _replace_folder(src: Path, dst: Path, out: Path) -> None:
    """Copy ``src`` (minus what is left out) to ``dst``, replacing what was there in one
    rename."""
    tmp, old = dst.with_name(f".tmp-{dst.name}"), dst.with_name(f".old-{dst.name}")
    for stale in (tmp, old):
        if stale.exists():
            shutil.rmtree(stale)
    shutil.copytree(src, tmp, ignore=_left_out)
    compress_tables(tmp)
    if write_scalars(src, tmp):
        shutil.rmtree(tmp / "tb", ignore_errors=True)  # only empty folders left there
    _redact(tmp, out)
    if dst.exists():
        dst.rename(old)
    tmp.rename(dst)
    if old.exists():
        shutil.rmtree(old)


def _merge_invocations(out: Path, dest: Path) -> int:
    """Append ``out``'s invocation lines that ``dest`` lacks; the number appended."""
    src = out / FILE
    if not src.exists():
        return 0
    have = (dest / FILE).read_text().splitlines() if (dest / FILE).exists() else []
    lines = _redacted(src.read_text(), out).splitlines()
    new = [line for line in lines if line.strip() and line not in have]
    if new:
        atomic_write_text(dest / FILE, "".join(f"{line}\n" for line in have + new))
    return len(new)


def _record_hash(folder: Path, record: str) -> str:
    """The settings hash in ``folder``'s finished record ("" when it records none)."""
    data = read_json(folder / record, "finished record",
                     "rerun the runner (experiment folder) or delete the folder and archive "
                     "again (archive)")
    return str(data.get("hash", "")) if isinstance(data, dict) else ""


def _conflicts(finished: list[tuple[Path, Path, str]]) -> dict[Path, str]:
    """{archived folder: why} for each whose settings hash differs from the incoming one's."""
    found = {}
    for src, dst, record in finished:
        if dst.exists():
            old = _record_hash(dst, record) if (dst / record).is_file() else "none"
            new = _record_hash(src, record)
            if old != new:
                found[dst] = (f"{str(dst)!r} holds a run with other settings (hash "
                              f"{old[:12]}, {str(src)!r} has {new[:12]})")
    return found


def _move_aside(dst: Path, dest: Path) -> Path:
    """Move the archived folder ``dst`` to ``dest/replaced/<kind>-<name>-<n>``."""
    n = 1
    while (aside := dest / "replaced" / f"{dst.parent.name}-{dst.name}-{n}").exists():
        n += 1
    aside.parent.mkdir(parents=True, exist_ok=True)
    dst.rename(aside)
    return aside


def archive(out: Path, dest: Path, replace: bool = False) -> dict[str, list[str]]:
    """Copy ``out``'s finished runs and baselines and its invocation log into ``dest``.

    A folder of ``dest`` with another settings hash than the incoming one is a
    :class:`RunSettingsError` before anything is copied, unless ``replace`` (moved to
    ``dest/replaced/``, module docstring).

    Returns:
        ``{"copied": [...], "unfinished": [...], "moved": [...]}``: folder names relative to
        ``out`` (``moved``: where the replaced ones went, relative to ``dest``).
    """
    out, dest = Path(out), Path(dest)
    if not (out / FILE).exists():
        raise FileNotFoundError(f"{out}: no {FILE}: not an experiment folder of the ablation "
                                f"runner (python -m sb3_essgg.experiments.ablation --out)")
    if out.resolve() == dest.resolve():
        raise ValueError(f"{dest}: the archive must be another folder than the experiment")
    done: dict[str, list[str]] = {"copied": [], "unfinished": [], "moved": []}
    finished = []
    for kind, record in FINISHED:
        for folder in sorted(p for p in (out / kind).glob("*") if p.is_dir()):
            if (folder / record).exists():
                finished.append((folder, dest / kind / folder.name, record))
            else:
                done["unfinished"].append(f"{kind}/{folder.name}")
    conflicts = _conflicts(finished)
    if conflicts and not replace:
        raise RunSettingsError(
            f"archive {str(dest)!r}: {'; '.join(conflicts.values())}; nothing was copied: "
            "archive into another folder, or --replace to move the archived folder(s) to "
            f"{str(dest / 'replaced')!r} and keep both")
    for folder, dst, _ in finished:
        if dst in conflicts:
            done["moved"].append(str(_move_aside(dst, dest).relative_to(dest)))
        dst.parent.mkdir(parents=True, exist_ok=True)
        _replace_folder(folder, dst, out)
        done["copied"].append(f"{dst.parent.name}/{folder.name}")
    _merge_invocations(out, dest)
    return done


def main(argv: list[str] | None = None) -> dict[str, list[str]]:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.experiments.archive",
                                description="Copy an experiment's finished runs and baselines "
                                            "without their checkpoints, for a later report.")
    p.add_argument("out", type=Path, help="the experiment folder (--out of the runner)")
    p.add_argument("dest", type=Path, help="the archive (created, or merged into)")
    p.add_argument("--replace", action="store_true",
                   help="move archived folders with other settings to DEST/replaced/ "
                        "instead of refusing")
    args = p.parse_args(argv)
    done = archive(args.out, args.dest, args.replace)
    for aside in done["moved"]:
        print(f"moved the archived folder with other settings to {args.dest / aside}")
    print(f"archived {len(done['copied'])} folders of {args.out} into {args.dest}")
    for name in done["unfinished"]:
        print(f"not finished, left out: {name} (rerun the runner on {args.out})",
              file=sys.stderr)
    return done


if __name__ == "__main__":
    run_command(main)
