"""The users and their roles (admin only); a new password also ends the account's log-in lockout."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter

from hmi_web.models import Done, UserIn, UserOut, problems
from hmi_web.routes.deps import Admin, AuditDep, ThrottleDep, UsersDep

router = APIRouter()


@router.get("/api/users", responses=problems(401, 403))
async def list_users(_: Admin, users: UsersDep) -> list[UserOut]:
    return [UserOut(**u) for u in users.list()]


@router.post("/api/users", responses=problems(401, 403, 409, 422))
async def add_user(
    body: UserIn, session: Admin, users: UsersDep, audit: AuditDep, throttle: ThrottleDep
) -> UserOut:
    """Add a user, or give one a new password and role (which ends its sessions and its lockout)."""
    old = await asyncio.to_thread(users.set, body.username, body.password, body.role, keep_an_admin=True)
    audit.record(session.user, "user_add", body.username, old, body.role)
    for kind, key in await asyncio.to_thread(throttle.unlock, body.username, ("account",)):
        audit.record(session.user, "login_unlocked", f"{kind} {key}")
    return UserOut(user=body.username, role=body.role)


@router.delete("/api/users/{name}", responses=problems(401, 403, 404, 409, 422))
async def delete_user(name: str, session: Admin, users: UsersDep, audit: AuditDep) -> Done:
    role = users.delete(name)
    audit.record(session.user, "user_delete", name, role, None)
    return Done()
