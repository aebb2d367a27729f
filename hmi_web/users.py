"""Users, roles, scrypt password hashes, and the sessions (with their CSRF tokens) of logged-in users.

Sessions are rows of the same SQLite file as the users, so a restart of the HMI logs nobody out.
A row holds the SHA-256 of the cookie's token (a copy of the file does not give usable cookies),
the user, the CSRF token and the idle expiry; the role is read from the user's row at every check,
so a role change applies to open sessions at once, and deleting a user or setting a new password
ends the user's sessions, also when another process (`plclab hmi --add-user`) does it. Every login
checks a hash, for an unknown user too, so the answer time does not tell which names exist.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import sqlite3
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from hmi_web.config import ROLES
from hmi_web.errors import BadValue, NotFound, WrongState

SCHEMA = """
CREATE TABLE IF NOT EXISTS users (
    name TEXT PRIMARY KEY, role TEXT NOT NULL, salt BLOB NOT NULL, hash BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS sessions (
    token_hash BLOB PRIMARY KEY, user TEXT NOT NULL, csrf TEXT NOT NULL, expires_s REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS sessions_user ON sessions (user);
"""
SCRYPT = {"n": 2**14, "r": 8, "p": 1, "dklen": 32, "maxmem": 64 * 1024 * 1024}
DEFAULT_IDLE_S = 30 * 60
# A session's expiry is pushed on (written) at most this often: an open WebSocket re-checks every 5 s,
# which must not become a disk write every 5 s. A session thus ends up to this much before idle_s.
REFRESH_S = 60.0
MIN_PASSWORD = 8


class UserError(BadValue):
    """A user name, role or password that cannot be used; the message names the field."""


class LastAdmin(WrongState):
    """The last admin cannot be deleted or demoted: nobody could manage the users any more."""


def hash_password(password: str, salt: bytes) -> bytes:
    return hashlib.scrypt(password.encode(), salt=salt, **SCRYPT)


def rank(role: str) -> int:
    return ROLES.index(role)


def token_hash(token: str) -> bytes:
    """Tokens are 256 random bits: a plain SHA-256 cannot be reversed, no slow hash is needed."""
    return hashlib.sha256(token.encode()).digest()


@dataclass(frozen=True)
class Session:
    user: str
    role: str
    token: str  # the cookie's value; only its hash is stored
    csrf: str

    def allows(self, role: str) -> bool:
        return rank(self.role) >= rank(role)

    def public(self) -> dict[str, str]:
        return {"user": self.user, "role": self.role, "csrf": self.csrf}


class Users:
    """The user table and the sessions; `clock` is the wall clock (expiries must survive a restart)."""

    def __init__(
        self, db: sqlite3.Connection, idle_s: float = DEFAULT_IDLE_S, clock: Callable[[], float] = time.time
    ) -> None:
        self.db = db
        self.idle_s = idle_s
        self.clock = clock
        self._lock = threading.Lock()
        self._dummy = hash_password("", b"0" * 16)
        db.executescript(SCHEMA)

    def count(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM users").fetchone()[0]

    def list(self) -> list[dict[str, str]]:
        rows = self.db.execute("SELECT name, role FROM users ORDER BY name").fetchall()
        return [{"user": name, "role": role} for name, role in rows]

    def role_of(self, name: str) -> str | None:
        row = self.db.execute("SELECT role FROM users WHERE name = ?", (name,)).fetchone()
        return row[0] if row else None

    def set(self, name: str, password: str, role: str, keep_an_admin: bool = False) -> str | None:
        """Create a user, or give an existing one a new password and role; the role it had (None: new).
        With `keep_an_admin` (an admin's change through the HMI) the last admin is not demoted."""
        old = self.role_of(name)
        if keep_an_admin and old == "admin" and role != "admin" and self.admins() == 1:
            raise LastAdmin(f"{name} is the last admin; make another admin first")
        if (
            not name
            or not name.replace("_", "").replace("-", "").replace(".", "").isalnum()
            or len(name) > 64
        ):
            raise UserError("username must be 1..64 letters, digits, '.', '_' or '-'")
        if role not in ROLES:
            raise UserError(f"role must be one of {', '.join(ROLES)}")
        if len(password) < MIN_PASSWORD:
            raise UserError(f"password must have at least {MIN_PASSWORD} characters")
        salt = secrets.token_bytes(16)
        hashed = hash_password(password, salt)  # outside the lock: session checks wait on it
        with self._lock:
            self.db.execute(
                "INSERT INTO users (name, role, salt, hash) VALUES (?, ?, ?, ?) ON CONFLICT(name) "
                "DO UPDATE SET role = excluded.role, salt = excluded.salt, hash = excluded.hash",
                (name, role, salt, hashed),
            )
            self._drop_sessions(name)
        return old

    def delete(self, name: str) -> str:
        """Delete a user and end its sessions; the role it had. NotFound, or LastAdmin for the last admin."""
        with self._lock:
            role = self.role_of(name)
            if role is None:
                raise NotFound(f"no user {name!r}")
            if role == "admin" and self.admins() == 1:
                raise LastAdmin(f"{name} is the last admin and cannot be deleted")
            self.db.execute("DELETE FROM users WHERE name = ?", (name,))
            self._drop_sessions(name)
        return role

    def admins(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM users WHERE role = 'admin'").fetchone()[0]

    def login(self, name: str, password: str) -> Session | None:
        row = self.db.execute("SELECT role, salt, hash FROM users WHERE name = ?", (name,)).fetchone()
        if row is None:
            hmac.compare_digest(hash_password(password, b"0" * 16), self._dummy)
            return None
        role, salt, stored = row
        if not hmac.compare_digest(hash_password(password, salt), stored):
            return None
        session = Session(name, role, secrets.token_urlsafe(32), secrets.token_urlsafe(32))
        now = self.clock()
        with self._lock:
            self.db.execute("DELETE FROM sessions WHERE expires_s < ?", (now,))
            self.db.execute(
                "INSERT INTO sessions (token_hash, user, csrf, expires_s) VALUES (?, ?, ?, ?)",
                (token_hash(session.token), name, session.csrf, now + self.idle_s),
            )
        return session

    def session(self, token: str | None) -> Session | None:
        """The session of a cookie value, its expiry pushed on; None if unknown, expired or its user gone."""
        if not token:
            return None
        key = token_hash(token)
        row = self.db.execute(
            "SELECT s.user, u.role, s.csrf, s.expires_s FROM sessions s JOIN users u ON u.name = s.user "
            "WHERE s.token_hash = ?",
            (key,),
        ).fetchone()
        if row is None:
            return None
        user, role, csrf, expires = row
        now = self.clock()
        if now > expires:
            self.logout(token)
            return None
        if now + self.idle_s - expires > REFRESH_S:
            with self._lock:
                self.db.execute(
                    "UPDATE sessions SET expires_s = ? WHERE token_hash = ?", (now + self.idle_s, key)
                )
        return Session(user, role, token, csrf)

    def logout(self, token: str) -> None:
        with self._lock:
            self.db.execute("DELETE FROM sessions WHERE token_hash = ?", (token_hash(token),))

    def _drop_sessions(self, name: str) -> None:
        self.db.execute("DELETE FROM sessions WHERE user = ?", (name,))
