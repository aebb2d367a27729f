"""The OPC UA server's own process (`python -m plc_runtime.server.opcua_process`): asyncua over the tags.

Started by server/opcua_tags.py, fed exactly as the Modbus tag server's process is (tag_process.py):
the tag map on stdin after each deploy (with the units and ranges of its tags), the tables through
shared memory, every accepted write passed back as a JSON line on stdout and applied by the scan
like a Modbus write. Objects/PLC is built by importing the NodeSet2 document of the map
(server/opcua_nodeset.py, the one `plclab tags --format opcua-nodeset` writes): a program's
variables under Objects/PLC/<program>, FB instances and structures as folders, the elements
`x[0]`..`x[n]` of an array as one array variable `x`; the node id is `ns=<plclab>;s=<TagDef.node>`.

Sessions authenticate with a user name and the project's engineering API token as password;
anonymous sessions are refused unless `[opcua] anonymous = "read"`, and may then only read,
browse and subscribe. Only the project's tags writable over Modbus are writable here, and only an
authenticated session may call Objects/PLC's Run, Stop and Restart (a line to the runtime, which
answers on stdin).
"""

from __future__ import annotations

import asyncio
import contextlib
import contextvars
import hmac
import json
import logging
import os
import socket
import struct
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from asyncua import Server, ua
from asyncua.common.connection import TransportLimits
from asyncua.crypto.cert_gen import setup_self_signed_certificate
from asyncua.crypto.permission_rules import USER_TYPES, SimpleRoleRuleset, User, UserRole
from asyncua.server.internal_session import InternalSession
from asyncua.server.user_managers import UserManager
from cryptography.x509.oid import ExtendedKeyUsageOID

from plc_runtime.io.shared import Segment, helper_config, messages, say
from plc_runtime.modbus_tables import Table
from plc_runtime.server.opcua_nodeset import METHODS, ROOT_ID, Engineering, nodeset, variables
from plc_runtime.server.tag_process import SENT, SharedTags, area_sizes
from plc_runtime.server.tagimage import TagImage
from plc_runtime.server.tagmap import ENCODINGS, OPCUA_NAMESPACE, TagDef, TagSettings, WordOrder

APP_URI = "urn:plclab:runtime"
CERT_DIR = "opcua"  # in the project's state directory: server.der, server.pem (the key, 0600)

# IEC 61131-3 elementary type -> OPC UA built-in type (TIME: its DINT milliseconds, as over Modbus).
VARIANTS: dict[str, ua.VariantType] = {
    "BOOL": ua.VariantType.Boolean,
    "SINT": ua.VariantType.SByte,
    "INT": ua.VariantType.Int16,
    "DINT": ua.VariantType.Int32,
    "LINT": ua.VariantType.Int64,
    "USINT": ua.VariantType.Byte,
    "UINT": ua.VariantType.UInt16,
    "UDINT": ua.VariantType.UInt32,
    "ULINT": ua.VariantType.UInt64,
    "BYTE": ua.VariantType.Byte,
    "WORD": ua.VariantType.UInt16,
    "DWORD": ua.VariantType.UInt32,
    "LWORD": ua.VariantType.UInt64,
    "REAL": ua.VariantType.Float,
    "LREAL": ua.VariantType.Double,
    "TIME": ua.VariantType.Int32,
    "LTIME": ua.VariantType.Int64,
}

MAX_SESSIONS = 16  # sessions at a time (asyncua's 1000 is far beyond a bench's SCADA and clients)
MAX_CONNECTIONS = 2 * MAX_SESSIONS  # TCP connections, with or without a session (asyncua's: 1000)
ACTIVATION_S = 10.0  # a connection that has no activated session by then is closed (asyncua's: 30)
MAX_MESSAGE_BYTES = 4 << 20  # the largest request or answer (asyncua's default: 100 MB)
BUFFER_BYTES = 65535
CALL_TIMEOUT_S = 10.0  # a method call the runtime has not answered by then: BadTimeout
REFUSED_LOG_S = 10.0  # at most one line of refused log-ins this often, with the count since the last

READ_ONLY_TYPES = set(USER_TYPES) - {
    ua.ObjectIds.WriteRequest_Encoding_DefaultBinary,
    ua.ObjectIds.CallRequest_Encoding_DefaultBinary,
}
SERVER = User(role=UserRole.Admin)  # asyncua's own writes (the server's, not a session's)
CALLER: contextvars.ContextVar[User | None] = contextvars.ContextVar("caller", default=None)
log = logging.getLogger("plclab.opcua")


def node_id(path: str, ns: int) -> ua.NodeId:
    return ua.NodeId(ua.String(path), ua.Int16(ns))


def status(code: int) -> ua.StatusCode:
    return ua.StatusCode(ua.UInt32(code))


@dataclass(frozen=True)
class OpcUaProcessConfig:
    host: str
    port: int
    settings: TagSettings
    segment: int  # file descriptor of the shared memory, inherited
    state: Path  # the project's state directory: the certificate is made and kept there
    name: str  # the project's name, the server's
    anonymous: bool = False  # anonymous sessions may read, browse and subscribe
    allow_none: bool = False  # the None security policy is offered beside Basic256Sha256
    publish_s: float = 0.1  # how often the nodes are refreshed from the shared tables


class Roles(SimpleRoleRuleset):
    """Authenticated sessions use every service but the address space's changes; anonymous ones
    (when allowed) only those that read."""

    def __init__(self) -> None:
        super().__init__()
        self.allowed = {
            UserRole.User: {ua.NodeId(ua.Int32(i)) for i in USER_TYPES},
            UserRole.Anonymous: {ua.NodeId(ua.Int32(i)) for i in READ_ONLY_TYPES},
        }

    def check_validity(self, user: User, action_type_id: ua.NodeId, body: Any) -> bool:
        return action_type_id in self.allowed.get(user.role, set())


@dataclass
class TokenUsers(UserManager):
    """A user name with the token as password; no user name: anonymous, when allowed."""

    anonymous: bool
    token: str = ""  # handed over on stdin after the start (never on the command line)
    refusals: int = 0  # refused since the last line
    logged: float = -REFUSED_LOG_S

    def get_user(self, iserver: Any, username: str | None = None, password: str | None = None,
                 certificate: Any = None) -> User | None:  # fmt: skip
        if username is None and password is None:
            return User(role=UserRole.Anonymous) if self.anonymous else None
        given = (password or "").encode() if isinstance(password, str) else bytes(password or b"")
        if self.token and username and hmac.compare_digest(given, self.token.encode()):
            return User(role=UserRole.User, name=username)
        self.refused(username)
        return None

    def refused(self, username: str | None) -> None:
        """One line per REFUSED_LOG_S at most, so a password guesser cannot fill the runtime's log."""
        self.refusals += 1
        now = time.monotonic()
        if now - self.logged >= REFUSED_LOG_S:
            more = f" ({self.refusals - 1} more since the last line)" if self.refusals > 1 else ""
            log.warning("opcua: log-in refused for user %r%s", username, more)
            self.logged, self.refusals = now, 0


@dataclass
class Variable:
    """One node: a tag, or the tags of an array's elements in index order."""

    node: ua.NodeId
    tags: list[TagDef]
    array: bool
    last: object = None

    @property
    def variant(self) -> ua.VariantType:
        return VARIANTS[self.tags[0].type]


def words(tag: TagDef, value: object) -> list[int]:
    """A value for one tag as the Modbus words the tag image takes (the inverse of `decode`)."""
    if tag.table.bits:
        return [int(bool(value))]
    raw = struct.pack(">" + ENCODINGS[tag.type][1], value)
    ordered = list(struct.unpack(f">{tag.registers}H", raw))
    return ordered if tag.word_order is WordOrder.HIGH_FIRST else ordered[::-1]


@dataclass
class AddressSpace:
    """Objects/PLC mirrored from the tag map served now; rebuilt when the map changes."""

    server: Server
    ns: int
    tags: SharedTags
    name: str
    root: Any = None
    imported: list[ua.NodeId] = field(default_factory=list)  # every node of Objects/PLC
    variables: dict[ua.NodeId, Variable] = field(default_factory=dict)
    generation: int | None = None
    units: dict[str, Engineering] = field(default_factory=dict)  # of the next map (opcua_tags)
    calls: Calls | None = None

    async def rebuild(self) -> None:
        await self.remove()
        tags = self.tags.image.tags
        self.imported = await self.server.import_xml(xmlstring=nodeset(tags, self.units, self.name))
        self.root = self.server.get_node(ua.NodeId(ua.Int32(ROOT_ID), ua.Int16(self.ns)))
        if self.calls is not None:
            for method, number in METHODS.items():
                self.server.link_method(
                    self.server.get_node(ua.NodeId(ua.Int32(number), ua.Int16(self.ns))),
                    self.calls.method(method),
                )
        self.variables = {}
        for uav in variables(tags):
            nid = node_id(uav.path, self.ns)
            self.variables[nid] = Variable(nid, list(uav.tags), uav.array)
        self.generation = self.tags.image.generation
        await self.write_changes()

    async def remove(self) -> None:
        """Delete the nodes imported last. Only Objects refers to them from outside (their other
        references are their own, deleted with them), so no node has to search the whole address
        space for references to them, as asyncua's recursive delete does for each (minutes for
        thousands of tags)."""
        if self.root is None:
            return
        await self.server.nodes.objects.delete_reference(self.root, ua.ObjectIds.Organizes)
        items = [ua.DeleteNodesItem(NodeId=n, DeleteTargetReferences=False) for n in self.imported]
        await self.server.iserver.isession.delete_nodes(ua.DeleteNodesParameters(NodesToDelete=items))
        self.root, self.imported = None, []

    async def refresh(self) -> None:
        """Take up a new map, then write the values that changed (subscribers are told of those)."""
        for table in Table:
            self.tags.refresh(table)
        if self.tags.image.generation != self.generation:
            await self.rebuild()
        else:
            await self.write_changes()

    async def write_changes(self) -> None:
        for variable in self.variables.values():
            if variable.array:
                value: object = [self.tags.value(t) for t in variable.tags]
            else:
                value = self.tags.value(variable.tags[0])
            if value != variable.last:
                variable.last = value
                await self.server.write_attribute_value(
                    variable.node, ua.DataValue(ua.Variant(value, variable.variant))
                )

    def write(self, variable: Variable, value: object) -> ua.StatusCode:
        """A client's write: through the tag image's check, to the runtime at the next scan."""
        values = list(cast(Sequence, value)) if variable.array else [value]
        if variable.array and len(values) != len(variable.tags):
            return status(ua.StatusCodes.BadIndexRangeNoData)
        for tag, item in zip(variable.tags, values, strict=True):
            try:
                encoded = words(tag, item)  # TIME: the wire's milliseconds, as read
            except (struct.error, OverflowError, TypeError):
                return status(ua.StatusCodes.BadOutOfRange)
            if self.tags.write(tag.table, tag.address, encoded) is not None:
                return status(ua.StatusCodes.BadOutOfRange)
        return status(ua.StatusCodes.Good)


@dataclass
class Calls:
    """Run, Stop, Restart: each call a line to the runtime, its answer awaited from stdin."""

    tags: SharedTags
    loop: asyncio.AbstractEventLoop
    pending: dict[int, asyncio.Future] = field(default_factory=dict)
    next_id: int = 0

    def method(self, name: str) -> Any:
        async def call(parent: ua.NodeId, *args: ua.Variant) -> list[ua.Variant]:
            user = CALLER.get()
            if user is None or user.role is not UserRole.User:
                raise ua.UaStatusCodeError(ua.StatusCodes.BadUserAccessDenied)
            self.next_id += 1
            call_id = self.next_id  # this call's, whatever others start while it waits
            answer = self.pending[call_id] = self.loop.create_future()
            self.tags.sent += 1  # a batch as a write's line is: the runtime counts them alike
            say(json.dumps({"call": name, "id": call_id, "user": user.name}))
            self.tags.sent_area.write(SENT.pack(self.tags.sent))
            try:
                refused = await asyncio.wait_for(answer, CALL_TIMEOUT_S)
            except TimeoutError:
                raise ua.UaStatusCodeError(ua.StatusCodes.BadTimeout) from None
            finally:
                self.pending.pop(call_id, None)
            if refused is not None:
                log.warning("opcua: %s refused: %s", name, refused)
                raise ua.UaStatusCodeError(ua.StatusCodes.BadInvalidState)
            return []

        return call

    def answered(self, call: int, refused: str | None) -> None:
        future = self.pending.get(call)
        if future is not None and not future.done():
            future.set_result(refused)


def track_callers() -> None:
    """Method callbacks are not told the session's user: each session's Call service names it."""
    plain = InternalSession.call

    async def call(session: InternalSession, params: list[ua.CallMethodRequest]) -> list[ua.CallMethodResult]:
        token = CALLER.set(session.user)
        try:
            return await plain(session, params)
        finally:
            CALLER.reset(token)

    InternalSession.call = call  # type: ignore[method-assign,assignment]


def route_writes(server: Server, space: AddressSpace) -> None:
    """Writes of a tag's value go to the runtime (never straight into the node); the rest as asyncua does."""
    service = server.iserver.attribute_service
    plain = service.write

    async def write(params: ua.WriteParameters, user: User = SERVER) -> list[ua.StatusCode]:
        results = []
        for item in params.NodesToWrite:
            variable = space.variables.get(item.NodeId)
            if variable is None:
                results.extend(await plain(ua.WriteParameters(NodesToWrite=[item]), user))
            elif item.AttributeId != ua.AttributeIds.Value or user.role is not UserRole.User:
                results.append(status(ua.StatusCodes.BadUserAccessDenied))
            elif not all(t.writable for t in variable.tags):
                results.append(status(ua.StatusCodes.BadNotWritable))
            elif (
                item.Value is None
                or item.Value.Value is None
                or item.Value.Value.VariantType is not variable.variant
            ):
                results.append(status(ua.StatusCodes.BadTypeMismatch))
            else:
                results.append(space.write(variable, item.Value.Value.Value))
        return results

    service.write = write  # type: ignore[method-assign]


async def certificate(state: Path, host: str) -> tuple[Path, Path]:
    """The server's self-signed certificate and key, made at the first start and kept in `state`."""
    folder = state / CERT_DIR
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    cert, key = folder / "server.der", folder / "server.pem"
    old = os.umask(0o077)
    try:
        await setup_self_signed_certificate(
            key, cert, APP_URI, socket.gethostname(),
            [ExtendedKeyUsageOID.CLIENT_AUTH, ExtendedKeyUsageOID.SERVER_AUTH],
            {"commonName": f"plclab runtime {host}", "organizationName": "plclab"},
        )  # fmt: skip
    finally:
        os.umask(old)
    return cert, key


async def serve(config: OpcUaProcessConfig, tags: SharedTags) -> None:
    users = TokenUsers(config.anonymous)
    server = Server(user_manager=users)
    server.limits = TransportLimits(
        max_recv_buffer=BUFFER_BYTES,
        max_send_buffer=BUFFER_BYTES,
        max_chunk_count=-(-MAX_MESSAGE_BYTES // BUFFER_BYTES),
        max_message_size=MAX_MESSAGE_BYTES,
    )
    InternalSession.max_connections = MAX_SESSIONS
    await server.init()
    server.iserver.max_connections = MAX_CONNECTIONS
    server.iserver.max_pending_activation_seconds = ACTIVATION_S
    server.set_endpoint(f"opc.tcp://{config.host}:{config.port}/plclab/")
    server.set_server_name(f"plclab {config.name}")
    await server.set_application_uri(APP_URI)
    policies = [
        ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
        ua.SecurityPolicyType.Basic256Sha256_Sign,
    ]
    if config.allow_none:
        policies.append(ua.SecurityPolicyType.NoSecurity)
    server.set_security_policy(policies, permission_ruleset=Roles())
    identities: list[type] = [ua.UserNameIdentityToken]
    if config.anonymous:
        identities.append(ua.AnonymousIdentityToken)
    server.set_identity_tokens(identities)
    cert, key = await certificate(config.state, config.host)
    await server.load_certificate(str(cert))
    await server.load_private_key(str(key))
    loop, closed = asyncio.get_running_loop(), asyncio.Event()
    space = AddressSpace(server, await server.register_namespace(OPCUA_NAMESPACE), tags, config.name)
    calls = space.calls = Calls(tags, loop)
    track_callers()
    route_writes(server, space)
    try:
        await server.start()
    except OSError:
        say(f"error cannot listen on {config.host}:{config.port}")
        return

    def read_messages() -> None:
        for message in messages():
            kind, *rest = cast(tuple, message)
            if kind == "map":
                generation, map_, error = rest
                loop.call_soon_threadsafe(tags.offer, map_, generation, error)
            elif kind == "units":
                loop.call_soon_threadsafe(setattr, space, "units", rest[0])
            elif kind == "called":
                loop.call_soon_threadsafe(calls.answered, *rest)
            elif kind == "token":
                users.token = rest[0]
        loop.call_soon_threadsafe(closed.set)

    threading.Thread(target=read_messages, name="opcua-map", daemon=True).start()
    bound = server.bserver
    say(f"bound {config.host} {bound.port if bound is not None else config.port}")
    try:
        while not closed.is_set():
            await space.refresh()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(closed.wait(), config.publish_s)
    finally:
        await server.stop()


def main() -> None:
    logging.basicConfig(level=logging.WARNING, format="%(message)s")  # the runtime's stderr
    if hasattr(os, "setpriority"):
        os.setpriority(os.PRIO_PROCESS, 0, 0)  # normal priority, whatever the runtime's (tag_process)
    config = helper_config()
    assert isinstance(config, OpcUaProcessConfig)
    segment = Segment(area_sizes(), config.segment)
    try:
        asyncio.run(serve(config, SharedTags(TagImage(config.settings), segment.areas, None)))
    finally:
        segment.close()


if __name__ == "__main__":  # run the package's copy, whose classes the pickled config names
    from plc_runtime.server.opcua_process import main as package_main

    package_main()
