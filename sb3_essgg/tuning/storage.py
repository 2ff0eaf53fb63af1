"""Optuna storage for tuning studies: RDB (sqlite embedded, PostgreSQL across machines) with
heartbeats, so a worker killed mid-trial leaves a FAIL trial (optionally retried) instead of a
trial RUNNING forever; or the zoo's journal file (``*.log``).

Optuna's RDB storage is the distributed engine: workers on one URL share the study, trial
numbers come from the database, and every worker sees every result.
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
    try:
        return _rdb_storage(url, engine_kwargs, heartbeat_interval, grace, max_retry)
    except ImportError as e:
        driver = getattr(e.__cause__, "name", None) or getattr(e, "name", None)
        raise ImportError(
            f"--storage {redact(url)!r} needs the database driver {driver!r}: for PostgreSQL "
            "install the extra (pip install -e '.[postgres]') and write the URL as "
            "postgresql+psycopg://USER:PASSWORD@HOST:PORT/DB") from e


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
    fresh database together race there and the loser gets ``table ... already exists``. It
    finds the schema complete on the next attempt.
    """
    for attempt in range(attempts):
        try:
            return make()
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.OperationalError):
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
    # a report may open the database while a worker is still creating it
    return _racing_schema(lambda: RDBStorage(url))
