"""Optuna storage for tuning studies: RDB (sqlite embedded, PostgreSQL across machines) with
heartbeats, so a worker killed mid-trial leaves a FAIL trial (optionally retried) instead of a
trial RUNNING forever; or the zoo's journal file (``*.log``).

Optuna's RDB storage is the distributed engine: workers on one URL share the study, trial
numbers come from the database, and every worker sees every result. A URL that cannot be opened
fails first, with a :class:`StorageURLError` naming it (password masked) and the fix.
"""

from __future__ import annotations

import random
import re
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import optuna
import sqlalchemy.exc
from optuna.storages import BaseStorage, RDBStorage, RetryHeartbeatStaleTrialCallback

#: ``python train.py -optimize`` without ``--storage`` uses this (under ``-f``).
DEFAULT_SQLITE = "optuna/essgg.db"
#: sqlite waits this long (s) for a lock held by another worker before failing.
SQLITE_TIMEOUT_S = 60
#: What a --storage value may be (for error messages).
EXPECTED = ("sqlite:///PATH, postgresql+psycopg://USER:PASSWORD@HOST:PORT/DB or a journal file "
            "ending in .log")


class StorageURLError(ValueError):
    """A ``--storage`` URL that cannot be opened; the one-line message names the URL (password
    masked), the reason and the fix."""


def default_storage_url(log_folder: str | Path) -> str:
    """``sqlite:///<log_folder>/optuna/essgg.db``."""
    return f"sqlite:///{Path(log_folder) / DEFAULT_SQLITE}"


def redact(url: str) -> str:
    """``url`` with any password replaced by ``***`` (for logs and reports)."""
    return re.sub(r"(://[^:/@]+:)[^@]*@", r"\1***@", url)


def make_storage(url: str, heartbeat_interval: int = 60, grace_period: int | None = None,
                 max_retry: int = 1) -> BaseStorage:
    """The storage behind ``url``.

    :param url: ``sqlite:///PATH`` (folder created), ``postgresql+psycopg://USER:PW@HOST/DB``
        (``pip install -e '.[postgres]'``), any other SQLAlchemy URL, or a path ending in
        ``.log`` (Optuna's journal file, as the zoo does; no heartbeat).
    :param heartbeat_interval: seconds between a running trial's heartbeats (RDB only).
    :param grace_period: seconds without a heartbeat after which a RUNNING trial is stale and
        is marked FAIL by the next worker that starts a trial (default 2 × interval).
    :param max_retry: re-queue a stale trial's params (``WAITING``) up to this many times;
        0 leaves it FAIL.
    """
    if url.endswith(".log"):
        Path(url).parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(url))
    if heartbeat_interval < 1:
        raise ValueError(f"--heartbeat-interval {heartbeat_interval!r}: expected ≥ 1 s")
    grace = 2 * heartbeat_interval if grace_period is None else grace_period
    if grace <= heartbeat_interval:
        raise ValueError(f"--grace-period {grace!r}: expected more than --heartbeat-interval "
                         f"({heartbeat_interval} s), or live trials would be failed")
    if max_retry < 0:
        raise ValueError(f"--max-retry {max_retry!r}: expected ≥ 0")
    engine_kwargs = {}
    if url.startswith("sqlite:///"):
        path = url.removeprefix("sqlite:///")
        if path and path != ":memory:":
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        engine_kwargs = {"connect_args": {"timeout": SQLITE_TIMEOUT_S}}
    check_url(url, engine_kwargs)
    return _rdb_storage(url, engine_kwargs, heartbeat_interval, grace, max_retry)


def check_url(url: str, engine_kwargs: dict | None = None) -> None:
    """Open and close one connection to ``url``, so that a bad URL fails here with a
    :class:`StorageURLError` rather than deep inside Optuna as a SQLAlchemy traceback.

    :raises StorageURLError: unparsable URL, unknown dialect, driver not installed, or no
        connection (server down, unknown host, database or user, wrong password).
    """
    shown = f"--storage {redact(url)!r}"
    try:
        engine = sqlalchemy.create_engine(url, **(engine_kwargs or {}))
    except sqlalchemy.exc.NoSuchModuleError:
        dialect = url.partition("://")[0]
        raise StorageURLError(f"{shown}: unknown database type {dialect!r}; expected "
                              f"{EXPECTED}") from None
    except sqlalchemy.exc.ArgumentError:
        raise StorageURLError(f"{shown}: not a database URL; expected {EXPECTED}") from None
    except ImportError as e:
        raise StorageURLError(
            f"{shown} needs the database driver {e.name!r}, which is not installed: for "
            "PostgreSQL install the extra (pip install -e '.[postgres]') and write the URL as "
            "postgresql+psycopg://USER:PASSWORD@HOST:PORT/DB") from None
    try:
        with engine.connect():
            pass
    except sqlalchemy.exc.OperationalError as e:
        # the driver's first line says which (refused, unknown host, no such database, auth)
        reason = (str(e.orig).strip() or type(e.orig).__name__).splitlines()[0]
        fix = ("check that the path names a file in an existing, writable folder"
               if engine.name == "sqlite" else "start the database server or fix the host, "
               "port, user, password or database name in the URL (a PostgreSQL database is "
               "made with createdb)")
        raise StorageURLError(f"{shown}: cannot connect ({reason}); {fix}") from None
    finally:
        engine.dispose()


def _rdb_storage(url: str, engine_kwargs: dict, heartbeat_interval: int, grace: int,
                 max_retry: int) -> RDBStorage:
    def make() -> RDBStorage:
        with warnings.catch_warnings():  # heartbeats are "experimental" in Optuna 5
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            retry = RetryHeartbeatStaleTrialCallback(max_retry=max_retry) if max_retry else None
            return RDBStorage(url, engine_kwargs=engine_kwargs,
                              heartbeat_interval=heartbeat_interval, grace_period=grace,
                              heartbeat_stale_trial_callback=retry)
    return _racing_schema(make)


def _racing_schema(make: Callable[[], RDBStorage], attempts: int = 5) -> RDBStorage:
    """``make()``, retried while another process is creating the database's schema.

    Opening an RDB storage creates its tables when they are missing; two processes opening a
    fresh database together race there and the loser gets ``table ... already exists``
    (sqlite: OperationalError; PostgreSQL: ProgrammingError ``DuplicateTable`` or an
    IntegrityError on its catalog). It finds the schema complete on the next attempt.
    """
    for attempt in range(attempts):
        try:
            return make()
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.OperationalError,
                sqlalchemy.exc.ProgrammingError):
            if attempt == attempts - 1:
                raise
            time.sleep(0.5 + random.random())
    raise AssertionError("unreachable")


def open_study_storage(url: str) -> BaseStorage:
    """Read-only use (reports): the storage behind ``url`` without heartbeats."""
    if url.endswith(".log"):
        if not Path(url).is_file():
            raise FileNotFoundError(f"--storage {url!r}: no such journal file")
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(url))
    if url.startswith("sqlite:///"):
        path = url.removeprefix("sqlite:///")
        if not Path(path).is_file():
            raise FileNotFoundError(f"--storage {url!r}: no such sqlite file {path!r}")
    check_url(url)
    # a report may open the database while a worker is still creating it
    return _racing_schema(lambda: RDBStorage(url))
