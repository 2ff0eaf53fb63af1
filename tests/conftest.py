import os
import shutil
import subprocess
import sys
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch

# Lets tests import the shared plain reference implementation (tests/reference.py).
sys.path.insert(0, str(Path(__file__).parent))
# The ablation runner with training stood in: fixtures no_training and preset.
pytest_plugins = ["runner_standin"]

ROOT = Path(__file__).resolve().parents[1]
#: A PostgreSQL SQLAlchemy URL of a database the tests may create databases beside (.ci/run).
POSTGRES_URL_VAR = "ESSGG_TEST_POSTGRES_URL"


@pytest.fixture(scope="module")
def one_torch_thread():
    """Small models on a shared 2-core machine: one intra-op thread is several times faster
    than two competing with other processes."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="session")
def postgres_server() -> Iterator[str]:
    """The URL of a PostgreSQL database: ``$ESSGG_TEST_POSTGRES_URL`` (CI's server), else a
    throwaway server of ``.ci/postgres.sh`` when ``initdb`` is on the PATH, else a skip with the
    reason; under ``CI=true`` a missing server is a failure, not a skip."""
    url = os.environ.get(POSTGRES_URL_VAR)
    if url:
        yield url
        return
    if shutil.which("initdb") is None:
        reason = f"no PostgreSQL server: {POSTGRES_URL_VAR} is not set and initdb is not on PATH"
        if os.environ.get("CI", "").lower() in ("true", "1"):
            pytest.fail(f"CI: {reason} (.ci/run starts one with .ci/postgres.sh)")
        pytest.skip(reason)
    # not under pytest's tmp_path: the server's user (postgres, when run as root) must enter it
    folder = tempfile.mkdtemp(prefix="essgg-pg-")
    script = str(ROOT / ".ci" / "postgres.sh")
    try:
        started = subprocess.run([script, "start", folder], capture_output=True, text=True,
                                 timeout=120)
        if started.returncode:
            pytest.fail(f".ci/postgres.sh start failed:\n{started.stderr[-3000:]}")
        yield started.stdout.strip()
    finally:
        subprocess.run([script, "stop", folder], timeout=120)


@pytest.fixture
def postgres_url(postgres_server: str) -> Iterator[str]:
    """A fresh, empty database on :func:`postgres_server`, dropped after the test."""
    import sqlalchemy

    base = sqlalchemy.engine.make_url(postgres_server)
    name = f"essgg_{uuid.uuid4().hex[:12]}"
    admin = sqlalchemy.create_engine(base, isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(sqlalchemy.text(f'CREATE DATABASE "{name}"'))
    try:
        yield base.set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as conn:  # FORCE: a killed worker's session may linger
            conn.execute(sqlalchemy.text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def storage_url(request, tmp_path: Path) -> str:
    """An empty Optuna RDB storage URL: a sqlite file in ``tmp_path``, or a PostgreSQL
    database (:func:`postgres_url`)."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path}/study.db"
    return request.getfixturevalue("postgres_url")
