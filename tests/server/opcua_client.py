"""A small independent OPC UA client, run by tests as its own process: prints one JSON answer.

    python tests/server/opcua_client.py URL USER PASSWORD SECURITY COMMAND ARGS...

USER "-" connects anonymously; SECURITY is "None" or "Basic256Sha256" (a client certificate is
made in the folder given as the first ARG). Commands: `read NODE...` ([value, variant type] each),
`browse NODE` (the browse names below it), `subscribe NODE N` (the first N data changes),
`endpoints` (the security policies offered), `sessions N NODE` (N sessions at once: "ok" or the
refusal of each, then NODE read by a session that is open), `write-bytes NODE SIZE` (a request of
about SIZE bytes, then NODE read over a new connection: [the answer or the refusal, the value]),
`units NODE` (its EngineeringUnits' display name and EURange)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import sys
from pathlib import Path

from asyncua import Client, ua
from asyncua.crypto.cert_gen import setup_self_signed_certificate
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
from cryptography.x509.oid import ExtendedKeyUsageOID


async def main(url: str, user: str, password: str, security: str, command: str, *args: str) -> object:
    client = Client(url, timeout=10)
    if user != "-":
        client.set_user(user)
        client.set_password(password)
    if security == "Basic256Sha256":
        folder = Path(args[0])
        args = args[1:]
        cert, key = folder / "client.der", folder / "client.pem"
        await setup_self_signed_certificate(
            key, cert, "urn:plclab:test-client", "localhost",
            [ExtendedKeyUsageOID.CLIENT_AUTH], {"commonName": "plclab test client"},
        )  # fmt: skip
        client.application_uri = "urn:plclab:test-client"
        await client.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key),
                                  mode=ua.MessageSecurityMode.SignAndEncrypt)  # fmt: skip
    if command == "sessions":
        return await sessions(url, user, password, int(args[0]), args[1])
    if command == "write-bytes":
        return await write_bytes(url, user, password, args[0], int(args[1]))
    if command == "endpoints":
        return sorted(
            {e.SecurityPolicyUri.rsplit("#", 1)[-1] for e in await client.connect_and_get_server_endpoints()}
        )
    async with client:
        if command == "read":
            answers = []
            for node_id in args:
                value = await client.get_node(node_id).read_data_value()
                answers.append([value.Value.Value, value.Value.VariantType.name])
            return answers
        if command == "browse":
            return [
                (await n.read_browse_name()).to_string()
                for n in await client.get_node(args[0]).get_children()
            ]
        if command == "units":
            node = client.get_node(args[0])
            unit = await (await node.get_child("0:EngineeringUnits")).read_value()
            span = await (await node.get_child("0:EURange")).read_value()
            return [unit.DisplayName.Text, span.Low, span.High]
        if command == "subscribe":
            changes: asyncio.Queue = asyncio.Queue()

            class Handler:
                def datachange_notification(self, node: object, value: object, data: object) -> None:
                    changes.put_nowait(value)

            subscription = await client.create_subscription(50, Handler())
            await subscription.subscribe_data_change(client.get_node(args[0]))
            return [await asyncio.wait_for(changes.get(), 10) for _ in range(int(args[1]))]
    raise SystemExit(f"unknown command {command}")


async def sessions(url: str, user: str, password: str, count: int, node_id: str) -> object:
    clients = []
    for _ in range(count):
        client = Client(url, timeout=10)
        client.set_user(user)
        client.set_password(password)
        clients.append(client)
    answers: list[str] = []
    for client in clients:  # one after the other: which one is refused is then certain
        try:
            await client.connect()
            answers.append("ok")
        except Exception as exc:
            answers.append(type(exc).__name__)
    try:
        opened = clients[answers.index("ok")]
        return [answers, (await opened.get_node(node_id).read_data_value()).Value.VariantType.name]
    finally:
        for client, answer in zip(clients, answers, strict=True):
            if answer == "ok":
                await client.disconnect()


async def write_bytes(url: str, user: str, password: str, node_id: str, size: int) -> object:
    client = Client(url, timeout=10)
    client.set_user(user)
    client.set_password(password)
    async with client:
        try:
            value = ua.DataValue(ua.Variant(b"x" * size, ua.VariantType.ByteString))
            await client.get_node(node_id).write_attribute(ua.AttributeIds.Value, value)
            answer = "Good"
        except Exception as exc:
            answer = type(exc).__name__
        with contextlib.suppress(Exception):
            await client.disconnect()  # the server may have closed the connection
    again = Client(url, timeout=10)
    again.set_user(user)
    again.set_password(password)
    async with again:
        return [answer, (await again.get_node(node_id).read_data_value()).Value.VariantType.name]


if __name__ == "__main__":
    try:
        print(json.dumps(asyncio.run(main(*sys.argv[1:]))))
    except Exception as exc:  # the refusal's status name, for the test to compare
        print(json.dumps({"error": type(exc).__name__}))
