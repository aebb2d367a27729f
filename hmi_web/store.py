"""The HMI's SQLite files: opened in WAL mode so readers (queries, exports) never block the writer.

They hold password hashes, session CSRF tokens and the audit log, so the data directory is 0700
and every file in it 0600: the database is created 0600 before SQLite opens it (SQLite gives its
-wal and -shm files the database's mode), and the modes of files made before are put right here.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

DIR_MODE = 0o700
FILE_MODE = 0o600
SIDE_FILES = ("", "-wal", "-shm", "-journal")


def private_dir(path: Path) -> None:
    """The directory made (with its parents) if missing, and 0700 either way."""
    path.mkdir(mode=DIR_MODE, parents=True, exist_ok=True)
    path.chmod(DIR_MODE)


def open_db(path: Path, schema: str) -> sqlite3.Connection:
    """A connection with the schema applied; `check_same_thread=False` because queries run on a worker."""
    private_dir(path.parent)
    os.close(os.open(path, os.O_RDWR | os.O_CREAT, FILE_MODE))
    for suffix in SIDE_FILES:
        side = path.with_name(path.name + suffix)
        if side.exists():
            side.chmod(FILE_MODE)
    db = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
    db.execute("PRAGMA journal_mode=WAL")
    db.execute("PRAGMA synchronous=NORMAL")
    db.executescript(schema)
    return db
