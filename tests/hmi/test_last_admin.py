"""The last admin: Users refuses to delete or demote it (an admin's change), so someone can always
manage the users; over HTTP the refusal is 409 with its sentence, the audit log unchanged."""

from __future__ import annotations

from pathlib import Path

import pytest

from hmi_web.errors import NotFound
from hmi_web.store import open_db
from hmi_web.users import LastAdmin, Users
from tests.hmi.conftest import login


@pytest.fixture
def users(tmp_path: Path) -> Users:
    users = Users(open_db(tmp_path / "data" / "hmi.sqlite", ""))
    users.set("root", "admin-pass", "admin")
    users.set("ada", "viewer-pass", "viewer")
    return users


def test_the_last_admin_is_neither_deleted_nor_demoted(users: Users) -> None:
    with pytest.raises(LastAdmin, match="^root is the last admin and cannot be deleted$"):
        users.delete("root")
    with pytest.raises(LastAdmin, match="^root is the last admin; make another admin first$"):
        users.set("root", "new-password", "engineer", keep_an_admin=True)
    assert users.role_of("root") == "admin"
    with pytest.raises(NotFound, match="^no user 'nobody'$"):
        users.delete("nobody")


def test_with_another_admin_either_may_go(users: Users) -> None:
    assert users.set("ada", "viewer-pass", "admin", keep_an_admin=True) == "viewer"
    assert users.set("root", "admin-pass", "engineer", keep_an_admin=True) == "admin"
    assert users.delete("root") == "engineer"
    assert users.list() == [{"user": "ada", "role": "admin"}]


def test_the_command_line_may_still_demote_it(users: Users) -> None:
    """plclab hmi --add-user is the way back in; it does not ask for the rule."""
    assert users.set("root", "admin-pass", "viewer") == "admin"
    assert users.admins() == 0


def test_over_http_the_refusal_is_409_with_its_sentence(hmi_client) -> None:
    c = hmi_client
    headers = login(c, "root")
    demote = c.post(
        "/api/users", json={"username": "root", "password": "admin-pass", "role": "viewer"}, headers=headers
    )
    assert (demote.status_code, demote.json()) == (
        409,
        {"detail": "root is the last admin; make another admin first"},
    )
    delete = c.delete("/api/users/root", headers=headers)
    assert (delete.status_code, delete.json()) == (
        409,
        {"detail": "root is the last admin and cannot be deleted"},
    )
    missing = c.delete("/api/users/nobody", headers=headers)
    assert (missing.status_code, missing.json()) == (404, {"detail": "no user 'nobody'"})
    actions = [e["action"] for e in c.hmi.audit.query(0, 2**62)]
    assert "user_add" not in actions and "user_delete" not in actions
    assert c.get("/auth/me").json()["role"] == "admin"  # the session survived: nothing was set
