"""How long the OPC UA server takes to rebuild Objects/PLC after a deploy, by the number of tags.

A rebuild removes the nodes of the old map and imports the NodeSet2 document of the new one
(server/opcua_process.py); while it runs the server answers no request. The importer's cost grows
faster than the tag count (asyncua keeps a node's references in a list and checks each new one
against it, so a folder of n variables costs n^2). Run: .venv/bin/python benchmarks/bench_opcua_rebuild.py
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass

from asyncua import Server

from plc_runtime.loader import load_sources
from plc_runtime.server.opcua_process import AddressSpace
from plc_runtime.server.tagmap import OPCUA_NAMESPACE, TagDef, tag_map

SIZES = (250, 500, 1000)


@dataclass
class Image:
    """The part of the shared tags a rebuild reads: the map and its generation."""

    tags: list[TagDef]
    generation: int = 1


@dataclass
class Shared:
    image: Image


async def measure(count: int) -> tuple[float, float]:
    declarations = "\n".join(f"  v{i} : REAL;" for i in range(count))
    instance = load_sources(
        {"b.st": f"PROGRAM MAIN\nVAR\n{declarations}\nEND_VAR\nEND_PROGRAM"}
    ).instantiate()
    server = Server()
    await server.init()
    space = AddressSpace(server, await server.register_namespace(OPCUA_NAMESPACE),
                         Shared(Image(tag_map(instance.variables(), program=instance.name))), "bench")  # type: ignore[arg-type]  # fmt: skip

    async def nothing() -> None:
        return None

    space.write_changes = nothing  # type: ignore[method-assign]  # no shared memory here: values aside
    started = time.perf_counter()
    await space.rebuild()
    built = time.perf_counter()
    await space.remove()
    return built - started, time.perf_counter() - built


def main() -> None:
    for count in SIZES:
        build_s, remove_s = asyncio.run(measure(count))
        print(f"{count:5d} tags: import {build_s:6.2f} s, remove {remove_s:6.3f} s")


if __name__ == "__main__":
    main()
