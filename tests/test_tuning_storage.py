"""Bad ``--storage`` URLs fail at once with one line naming the URL (password masked), the
reason and the fix, not with a SQLAlchemy traceback: one test per kind of failure."""

from __future__ import annotations

import socket
import sys
import uuid

import pytest
import sqlalchemy

from sb3_essgg.tuning.storage import StorageURLError, make_storage, open_study_storage


def storage_error(url: str, opener=make_storage) -> str:
    """The message of the error opening ``url``, checked to be one line with no password and
    no chained SQLAlchemy/driver traceback."""
    with pytest.raises(StorageURLError) as info:
        opener(url)
    message = str(info.value)
    assert "\n" not in message and "secret" not in message
    assert info.value.__cause__ is None and info.value.__suppress_context__
    return message


def test_unknown_dialect_and_unparsable_url():
    message = storage_error("postgress://u:secret@127.0.0.1/db")
    assert message.startswith("--storage 'postgress://u:***@127.0.0.1/db': unknown database "
                              "type 'postgress'; expected sqlite:///PATH, postgresql+psycopg://")
    message = storage_error("study.db", open_study_storage)
    assert "'study.db': not a database URL; expected sqlite:///PATH" in message


def test_missing_driver_names_the_postgres_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "psycopg", None)  # as if installed without the extra
    message = storage_error("postgresql+psycopg://u:secret@127.0.0.1/db")
    assert "'postgresql+psycopg://u:***@127.0.0.1/db' needs the database driver 'psycopg'" \
        in message and "pip install -e '.[postgres]'" in message


def test_unreachable_server_and_unopenable_sqlite_file(tmp_path):
    with socket.socket() as held:  # bound, never listening: connections are refused
        held.bind(("127.0.0.1", 0))
        port = held.getsockname()[1]
        message = storage_error(f"postgresql+psycopg://u:secret@127.0.0.1:{port}/db")
    assert f"'postgresql+psycopg://u:***@127.0.0.1:{port}/db': cannot connect (" in message
    assert "Connection refused" in message and "start the database server" in message
    message = storage_error(f"sqlite:///{tmp_path}")  # a folder, not a file
    assert f"'sqlite:///{tmp_path}': cannot connect (unable to open database file); check " \
        "that the path names a file in an existing, writable folder" in message


def test_missing_database_on_a_running_postgres_server(postgres_server):
    missing = f"essgg_missing_{uuid.uuid4().hex[:8]}"
    url = sqlalchemy.engine.make_url(postgres_server).set(database=missing, password="secret")
    message = storage_error(url.render_as_string(hide_password=False))
    assert f"/{missing}': cannot connect (" in message and "postgres:***@" in message
    assert f'database "{missing}" does not exist' in message and "createdb" in message
