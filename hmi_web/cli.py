"""`plclab hmi`: serve the SCADA HMI, or add a user (`--add-user`) or end a lockout (`--unlock`) and exit.

There is no default password: the first start without users creates `admin` with the password
in PLCLAB_HMI_ADMIN_PASSWORD, or else with a random one-time password it prints once;
`--add-user` asks on the terminal (or reads PLCLAB_HMI_PASSWORD).
"""

from __future__ import annotations

import argparse
import getpass
import os
import secrets
import sqlite3
import sys
from pathlib import Path

from hmi_web.audit import Audit
from hmi_web.config import MIMIC_RIGS, ROLES, HmiConfigError, load_config
from hmi_web.historian import HistorianError
from hmi_web.poller import HostPort
from hmi_web.store import open_db
from hmi_web.throttle import KINDS, LoginThrottle, Policy
from hmi_web.users import UserError, Users

ADMIN_PASSWORD_ENV = "PLCLAB_HMI_ADMIN_PASSWORD"
PASSWORD_ENV = "PLCLAB_HMI_PASSWORD"
DATA_ENV = "PLCLAB_HMI_DATA"


def default_data() -> Path:
    if os.environ.get(DATA_ENV):
        return Path(os.environ[DATA_ENV])
    state = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(state) / "plclab" / "hmi"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "hmi", help="serve the SCADA web HMI (tags, trends, alarms, engineering)", description=__doc__
    )
    parser.add_argument("--plc", default="127.0.0.1:5502", metavar="HOST:PORT", help="PLC tag server")
    parser.add_argument(
        "--api",
        default="http://127.0.0.1:8000",
        metavar="URL",
        help="engineering API ('' for a PLC without one)",
    )
    parser.add_argument(
        "--api-token-file",
        type=Path,
        default=None,
        metavar="PATH",
        help="the runtime's API token (its state directory's api.token; $PLCLAB_API_TOKEN overrides it)",
    )
    parser.add_argument("--plant", default=None, metavar="HOST:PORT", help="the rig's I/O module")
    parser.add_argument(
        "--tags",
        type=Path,
        default=None,
        metavar="FILE",
        help="tag list (.json/.csv); default: the map from the engineering API",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE",
        help="HMI configuration (TOML; default hmi_web/default.toml)",
    )
    parser.add_argument(
        "--rig",
        default=None,
        choices=sorted(MIMIC_RIGS),
        help="the rig the overview draws (default: the configuration's [mimic] rig, silva2013)",
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8080, help="HTTP port (default 8080)")
    parser.add_argument(
        "--data",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"SQLite files (default ${DATA_ENV} or ~/.local/state/plclab/hmi)",
    )
    parser.add_argument(
        "--add-user", default=None, metavar="NAME", help="add a user (or set its password) and exit"
    )
    parser.add_argument(
        "--role", default="operator", choices=ROLES, help="role of --add-user (default operator)"
    )
    parser.add_argument(
        "--unlock",
        default=None,
        metavar="NAME",
        help="end the log-in lockout of an account or client address and exit",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    data = args.data or default_data()
    try:
        users = Users(open_db(data / "hmi.sqlite", ""))
    except OSError as exc:
        print(f"plclab hmi: cannot use the data directory {data} ({exc})", file=sys.stderr)
        return 1
    if args.unlock:
        if not unlock(data, users.db, args.unlock, KINDS):
            print(f"plclab hmi: neither account nor address {args.unlock} is locked out; nothing changed")
        return 0
    if args.add_user:
        status = add_user(users, args.add_user, args.role)
        if status == 0:
            unlock(data, users.db, args.add_user, ("account",))
        return status
    if users.count() == 0 and not first_user(users):
        return 1
    print(
        f"plclab hmi: {users.count()} user(s) in {data}; add one or reset a password with "
        "plclab hmi --add-user NAME --role ROLE",
        flush=True,
    )
    try:
        config = load_config(args.config, args.rig)
        plc = HostPort.parse(args.plc, 5502)
        plant = HostPort.parse(args.plant, 5020) if args.plant else None
    except (HmiConfigError, ValueError) as exc:
        print(f"plclab hmi: {exc}", file=sys.stderr)
        return 2
    return serve(args, config, plc, plant, data)


def serve(args: argparse.Namespace, config, plc: HostPort, plant: HostPort | None, data: Path) -> int:
    import uvicorn

    from hmi_web.app import create_app
    from hmi_web.idle import IdleLimitedH11
    from hmi_web.service import Hmi, Settings

    settings = Settings(plc, args.api or None, plant, args.tags, config, data, args.api_token_file)
    try:
        app = create_app(Hmi(settings))
    except HistorianError as exc:
        print(f"plclab hmi: {exc}", file=sys.stderr)
        return 1
    print(
        f"plclab hmi: http://{args.host}:{args.port}/ (PLC {plc}, API {args.api or 'none'}, "
        f"rig {plant or 'none'}, data {data})",
        flush=True,
    )
    try:
        uvicorn.run(
            app,
            host=args.host,
            port=args.port,
            log_level="warning",
            limit_concurrency=config.max_connections,
            timeout_keep_alive=config.keep_alive_s,
            http=IdleLimitedH11,
            # Compressing each client's copy of every batch would cost a core at plant scale (5,000
            # tags at 10 Hz to 20 clients); the messages go out as the one shared encoding instead.
            ws_per_message_deflate=False,
        )
    except SystemExit:
        print(f"plclab hmi: cannot listen on {args.host}:{args.port}", file=sys.stderr)
        return 1
    return 0


def add_user(users: Users, name: str, role: str) -> int:
    try:
        password = os.environ.get(PASSWORD_ENV) or ask_password(name)
    except EOFError:
        print("\nplclab hmi: no password given; nothing saved", file=sys.stderr)
        return 2
    if password is None:
        print(f"plclab hmi: no terminal to ask for the password; set {PASSWORD_ENV}", file=sys.stderr)
        return 2
    try:
        users.set(name, password, role)
    except UserError as exc:
        print(f"plclab hmi: {exc}", file=sys.stderr)
        return 2
    print(f"plclab hmi: user {name} ({role}) saved")
    return 0


def unlock(data: Path, db: sqlite3.Connection, name: str, kinds: tuple[str, ...]) -> bool:
    """Forget the log-in failures of `name` (an account, or a client address); whether a wait ended.
    The audit log names the operating-system user who ran the command."""
    ended = LoginThrottle(data / "hmi.sqlite", Policy()).unlock(name, kinds)
    for kind, key in ended:
        Audit(db).record(getpass.getuser(), "login_unlocked", f"{kind} {key}")
        print(f"plclab hmi: {kind} {key} may log in again (its lockout or wait is ended)")
    return bool(ended)


def first_user(users: Users) -> bool:
    """`admin` from PLCLAB_HMI_ADMIN_PASSWORD, else asked for on a terminal, else with a one-time
    password printed once (docker, or `plclab demo`, which starts the HMI with no stdin)."""
    password = os.environ.get(ADMIN_PASSWORD_ENV)
    if password is not None:
        try:
            users.set("admin", password, "admin")
        except UserError as exc:
            print(f"plclab hmi: {ADMIN_PASSWORD_ENV}: {exc}", file=sys.stderr)
            return False
        return True
    if sys.stdin.isatty():
        print("plclab hmi: first start: choose the password of user admin (role admin)", flush=True)
        while True:
            try:
                password = ask_password("admin")
            except EOFError:
                print("\nplclab hmi: no password given; no user created", file=sys.stderr)
                return False
            try:
                users.set("admin", password or "", "admin")
                return True
            except UserError as exc:
                print(f"plclab hmi: {exc}; try again", file=sys.stderr)
    password = secrets.token_urlsafe(12)
    users.set("admin", password, "admin")
    print(
        f"plclab hmi: first start: log in as admin with password {password} "
        "(shown once; change it under Users)",
        flush=True,
    )
    return True


def ask_password(name: str) -> str | None:
    """The password typed twice on a terminal; None without one."""
    if not sys.stdin.isatty():
        return None
    while True:
        first = getpass.getpass(f"password for {name}: ")
        if first == getpass.getpass("again: "):
            return first
        print("the two passwords differ; try again", file=sys.stderr)
