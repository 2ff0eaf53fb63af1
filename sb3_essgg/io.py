"""Files the package writes and reads: atomic writes and validated, versioned ``.npz`` files.

Every artifact (scenes, demonstrations, caches, checkpoints of imitation, reports, plots) is
written through :func:`atomic_open`: a temporary file in the destination's folder whose name
holds the process id (two writers never share one), flushed and ``fsync``-ed, then
``os.replace``-d onto the destination. Readers see the old file or the new one, never half of
one, and an interrupted write leaves the destination untouched (the temporary file is removed).

:class:`NpzSchema` validates an ``.npz`` against its format: the file exists and unpacks, every
field is present with the expected dtype kind and number of dimensions, ``format_version`` is
the one this package reads, and the fields named ``finite`` hold no NaN or infinity. Errors are
raised as the schema's own exception type and name the file, the field and what was expected.

:func:`read_file` is the one way bookkeeping files (JSON records, CSV tables, torch state) are
read back: a file that exists but does not parse (truncated, hand-edited, not text) raises
:class:`CorruptFileError` naming the file, what it is and what to do, instead of a bare
``JSONDecodeError`` / ``UnicodeDecodeError`` / ``ParserError`` that names nothing.

Append-only logs (one JSON record a line) are written with :func:`append_line` and read with
:func:`read_jsonl`: a record always starts on a fresh line (a file cut mid-line gets its
newline first, so the next record is not glued onto the torn one), and a reader skips a line
that does not parse with a warning naming the file and the line number, keeping every other
record.

:func:`stored` finds a file kept gzip-compressed (an archive stores ``x.csv`` as ``x.csv.gz``):
:func:`read_file` and :func:`read_monitor_csv` read either, :func:`table_files` globs both.

:func:`read_monitor_csv` reads SB3's Monitor CSVs, written a row at a time by a process that
may be killed mid-row: a last row without its line end is torn and dropped with a warning (the
rows before it are kept); a row in the middle that does not fit the header is a
:class:`CorruptFileError` naming the file and the line.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import os
import pickle
import tempfile
import warnings
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, TypeVar

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

PathLike = str | os.PathLike
T = TypeVar("T")

#: What parsers raise on a file that is not what it should be: JSON and CSV errors and
#: UnicodeDecodeError are ValueErrors; torch raises RuntimeError / UnpicklingError / EOFError on
#: a truncated zip or pickle.
_PARSE_ERRORS = (ValueError, KeyError, TypeError, RuntimeError, EOFError, OSError,
                 pickle.UnpicklingError, zipfile.BadZipFile, zlib.error)


class CorruptFileError(ValueError):
    """A file that exists but does not read back as what it should be."""


#: The suffix of a file kept gzip-compressed beside its name (``x.csv`` → ``x.csv.gz``).
GZ = ".gz"


def stored(path: PathLike) -> Path:
    """``path``, or its gzip-compressed ``path.gz`` where only that exists."""
    path = Path(path)
    packed = path.with_name(path.name + GZ)
    return packed if not path.is_file() and packed.is_file() else path


def table_files(folder: PathLike, pattern: str) -> list[Path]:
    """The files of ``folder`` matching ``pattern``, plain or gzip-compressed, sorted by their
    plain name (a name present both ways counts once, as the plain file)."""
    folder = Path(folder)
    found = {p.name: p for p in folder.glob(pattern + GZ)}
    found = {name[:-len(GZ)]: p for name, p in found.items()}
    found.update({p.name: p for p in folder.glob(pattern)})
    return [found[name] for name in sorted(found)]


def read_text(path: PathLike) -> str:
    """The UTF-8 text of ``path`` (a ``.gz`` file decompressed)."""
    path = Path(path)
    if path.name.endswith(GZ):
        return gzip.decompress(path.read_bytes()).decode("utf-8")
    return path.read_text(encoding="utf-8")


def read_file(path: PathLike, load: Callable[[Path], T], what: str, fix: str) -> T:
    """``load(path)``; a file that does not parse raises :class:`CorruptFileError`.

    :param what: how the message names the file, e.g. ``"run record"``.
    :param fix: what to do about it, e.g. ``"delete it and rerun to recompute the run"``.
    A missing file raises ``FileNotFoundError`` naming ``what`` (callers check presence first
    where absence is normal). Where only ``path.gz`` exists, that is read (:func:`stored`).
    """
    path = stored(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} {str(path)!r} does not exist; {fix}")
    try:
        return load(path)
    except _PARSE_ERRORS as exc:
        raise CorruptFileError(f"{what} {str(path)!r} is truncated or corrupt "
                               f"({type(exc).__name__}: {exc}); {fix}") from exc


def read_csv_table(path: PathLike, what: str, fix: str, columns: tuple[str, ...] = (),
                   numeric: tuple[str, ...] = (), dtype: dict[str, Any] | None = None
                   ) -> pd.DataFrame:
    """The CSV table in ``path`` through :func:`read_file`, with a
    :class:`CorruptFileError` naming the file when it lacks one of ``columns`` or a
    ``numeric`` column holds a value that is not a number (the first such line named)."""
    import pandas as pd

    df = read_file(path, lambda p: pd.read_csv(p, dtype=dtype), what, fix)
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise CorruptFileError(f"{what} {str(path)!r}: missing columns {missing} (it has "
                               f"{list(df.columns)}); {fix}")
    for column in numeric:
        values = pd.to_numeric(df[column], errors="coerce")
        bad = values.isna() & df[column].notna()
        if bad.any():
            row = int(bad.to_numpy().argmax())
            raise CorruptFileError(f"{what} {str(path)!r} line {row + 2}: column {column!r} "
                                   f"holds {df[column].iloc[row]!r}, not a number; {fix}")
        df[column] = values
    return df


def read_json(path: PathLike, what: str, fix: str) -> Any:
    """The JSON value in ``path`` (UTF-8), through :func:`read_file`."""
    return read_file(path, lambda p: json.loads(p.read_text(encoding="utf-8")), what, fix)


def append_line(path: PathLike, line: str) -> None:
    """Append ``line`` (one record, no newline inside) to ``path`` as one ``O_APPEND`` write,
    on a fresh line: when the file does not end in a newline (a torn last record) one goes
    first. Not temp file + rename: several processes may append at once, and a rename would
    drop one's record (two writers that both find the file torn leave a blank line, which
    readers skip)."""
    if "\n" in line:
        raise ValueError(f"append_line {str(path)!r}: a record is one line, got a newline in it")
    fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        size = os.fstat(fd).st_size
        torn = size > 0 and os.pread(fd, 1, size - 1) != b"\n"
        os.write(fd, (b"\n" if torn else b"") + line.encode("utf-8") + b"\n")
        os.fsync(fd)
    finally:
        os.close(fd)


def read_jsonl(path: PathLike, what: str) -> list[dict[str, Any]]:
    """The records (JSON objects) of the append-only log ``path``, one a line, in order; blank
    lines are skipped, and so is a line that is no JSON object (a torn write), with a warning naming
    ``what``, the file and the line number. A file that is not text is a
    :class:`CorruptFileError`."""
    def parse(p: Path) -> list[dict[str, Any]]:
        records = []
        for number, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                if not isinstance(record, dict):
                    raise ValueError(f"a JSON {type(record).__name__}, not an object")
            except ValueError as exc:
                warnings.warn(f"{what} {str(p)!r} line {number} is torn or corrupt "
                              f"({exc}); skipped, the other records are kept", stacklevel=2)
                continue
            records.append(record)
        return records

    return read_file(path, parse, what, "it is an append-only log: move it aside to start "
                                        "a new one")


def _monitor_rows(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(the rows without a torn last one, the JSON header) of a Monitor CSV."""
    import pandas as pd

    text = read_text(path)
    first, _, body = text.partition("\n")
    if not first.startswith("#"):
        raise ValueError("the first line is not the Monitor's '#{...}' header")
    header = json.loads(first[1:])
    float(header["t_start"])  # what readers of several envs' files align their times by
    lines = body.splitlines(keepends=True)
    if lines and not lines[-1].endswith(("\n", "\r")):
        warnings.warn(f"Monitor CSV {str(path)!r} line {len(lines) + 1}: the last row is torn "
                      f"(cut mid-write: {lines[-1]!r}); dropped, the {max(len(lines) - 2, 0)} "
                      "rows before it are kept", stacklevel=4)
        lines = lines[:-1]
    rows = list(csv.reader(lines))
    for number, row in enumerate(rows[1:], 3):
        try:
            if len(row) != len(rows[0]):
                raise ValueError(f"{len(row)} fields, the header has {len(rows[0])}")
            [float(v) for v in row]
        except ValueError as exc:
            raise ValueError(f"line {number}: {exc}: {','.join(row)!r}") from None
    return pd.read_csv(io.StringIO("".join(lines))), header


def read_monitor_csv(path: PathLike, fix: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(the episodes, the JSON header: ``t_start``, …) of the Monitor CSV ``path`` (module
    docstring: a torn last row is dropped with a warning); ``fix`` ends error messages."""
    return read_file(path, _monitor_rows, "Monitor CSV", fix)


@contextmanager
def atomic_open(path: PathLike, mode: str = "wb", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; on a clean exit it replaces ``path``.

    ``mode`` is ``"wb"`` or ``"w"`` (text: ``kwargs`` go to :func:`open`, e.g. ``newline``).
    Missing parent folders are created. On an exception the temporary file is deleted and
    ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode={mode!r}: expected 'w' or 'wb'")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)  # same folder, so a rename: atomic on POSIX and Windows
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


def atomic_write_json(path: PathLike, data: Any) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically; returns ``path``."""
    return atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def atomic_savez(path: PathLike, arrays: Mapping[str, Any], compressed: bool = True) -> Path:
    """``np.savez[_compressed]`` of ``arrays`` to ``path`` atomically; returns ``path``."""
    save = np.savez_compressed if compressed else np.savez
    with atomic_open(path, "wb") as fh:
        save(fh, **arrays)
    return Path(path)


def atomic_torch_save(obj: Any, path: PathLike) -> Path:
    """``torch.save(obj)`` to ``path`` atomically; returns ``path``."""
    import torch  # only the writers of torch files need it

    with atomic_open(path, "wb") as fh:
        torch.save(obj, fh)
    return Path(path)


@dataclass(frozen=True)
class NpzSchema:
    """The format of one kind of ``.npz`` file.

    Attributes:
        what: how errors name the file, e.g. ``"scene file"``.
        version: the ``format_version`` this package reads (a 0-d int field every file has).
        fields: field name → (accepted dtype kinds, e.g. ``"i"`` or ``"iu"``; ndim).
        error: exception type raised (a ``ValueError`` subclass).
        regenerate: how to make a valid file, appended to version errors.
        finite: float fields that must hold no NaN / infinity.
    """

    what: str
    version: int
    fields: Mapping[str, tuple[str, int]]
    error: type[ValueError] = ValueError
    regenerate: str = ""
    finite: tuple[str, ...] = field(default=())

    def load(self, path: PathLike) -> dict[str, np.ndarray]:
        """All arrays of the file at ``path``, validated (see the module docstring)."""
        path = Path(path)
        where = f"{self.what} {str(path)!r}"
        if not path.is_file():
            raise self.error(f"{where} does not exist")
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise self.error(f"{where} is truncated or corrupt ({type(exc).__name__}: {exc})"
                             ) from exc
        self.check(arrays, where)
        return arrays

    def check(self, arrays: Mapping[str, np.ndarray], where: str) -> None:
        """Raise ``self.error`` naming ``where`` and the field if ``arrays`` do not fit."""
        for key, (kinds, ndim) in {"format_version": ("i", 0), **self.fields}.items():
            if key not in arrays:
                raise self.error(f"{where}: missing field {key!r}")
            a = arrays[key]
            if a.dtype.kind not in kinds or a.ndim != ndim:
                raise self.error(f"{where}: field {key!r} has dtype {a.dtype} and {a.ndim} "
                                 f"dimensions, expected kind {kinds!r} with {ndim} dimensions")
        version = int(arrays["format_version"])
        if version != self.version:
            hint = f"; {self.regenerate}" if self.regenerate else ""
            raise self.error(f"{where}: field 'format_version' is {version}, this sb3_essgg "
                             f"reads version {self.version}{hint}")
        for key in self.finite:
            a = arrays[key]
            if not np.all(np.isfinite(a)):
                bad = int(np.count_nonzero(~np.isfinite(a)))
                raise self.error(f"{where}: field {key!r} holds {bad} NaN or infinite values, "
                                 "expected finite numbers")


def ensure_writable_dir(path: PathLike, what: str = "output folder") -> Path:
    """Create the folder ``path`` if needed and check that a file can be written in it, so a
    job fails before its work rather than when it saves the result; returns ``path``.

    Raises ValueError naming ``what``, the folder and the operating system's reason.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ValueError(f"{what} {str(path)!r} is not a writable folder "
                         f"({exc.strerror or exc}): expected a folder this user can write to"
                         ) from exc
    return path


def fresh_dir(path: PathLike) -> Path:
    """``path`` when it does not exist or is an empty folder, else the first of ``<path>-2``,
    ``<path>-3``, … that is: a folder name no earlier command has written into."""
    path = Path(path)
    candidate, k = path, 1
    while candidate.exists() and (not candidate.is_dir() or any(candidate.iterdir())):
        k += 1
        candidate = path.with_name(f"{path.name}-{k}")
    return candidate
