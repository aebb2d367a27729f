"""`plclab tags --format opcua-nodeset`: a UANodeSet (OPC UA Part 6 annex F) a fresh asyncua server
imports with its own importer (`Server.import_xml`), browsed there; its structure checked element
by element; units and ranges from a subrange type and from the project's HMI catalogue."""

from __future__ import annotations

import asyncio
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from plc_runtime.server.opcua_nodeset import (
    UNECE_URI,
    CatalogueError,
    Engineering,
    catalogue_path,
    read_catalogue,
    unit_id,
)
from tests.conftest import REPO

asyncua = pytest.importorskip("asyncua")
ua = asyncua.ua

UA = "{http://opcfoundation.org/UA/2011/03/UANodeSet.xsd}"
PROGRAM = """PROGRAM Mixer
VAR
  speed : REAL := 1.5;
  level : INT(0..100);
  arr : ARRAY[0..2] OF DINT;
  t : TON;
  run AT %QX0.0 : BOOL;
  gates : ARRAY[1..2] OF INT(0..10);
END_VAR
END_PROGRAM
"""
CATALOGUE = """[display."SPEED"]
unit = "cm"
min = -10.0
max = 10.0
description = "cart speed"

[display."LEVEL"]
unit = "%"
scale = 0.5
"""


def export(tmp_path: Path) -> str:
    (tmp_path / "mixer.st").write_text(PROGRAM, encoding="utf-8")
    project = tmp_path / "mixer.toml"
    project.write_text('name = "mixer"\nprograms = ["mixer.st"]\n', encoding="utf-8")
    catalogue_path(project).write_text(CATALOGUE, encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "plc_runtime.cli", "tags", str(project), "--format", "opcua-nodeset"],
        capture_output=True, text=True, cwd=REPO, timeout=60,
    )  # fmt: skip
    assert done.returncode == 0 and done.stderr == "", done.stderr
    return done.stdout


def test_the_nodeset_has_the_schemas_structure(tmp_path):
    root = ET.fromstring(export(tmp_path))
    assert root.tag == f"{UA}UANodeSet"
    assert [u.text for u in root.iter(f"{UA}Uri")] == ["urn:plclab:tags"]
    aliases = {a.get("Alias"): a.text for a in root.iter(f"{UA}Alias")}
    assert (
        aliases["Float"] == "i=10"
        and aliases["HasComponent"] == "i=47"
        and aliases["EUInformation"] == "i=887"
    )
    nodes = {
        n.get("NodeId"): n for n in root if n.tag in (f"{UA}UAObject", f"{UA}UAVariable", f"{UA}UAMethod")
    }
    for node_id, node in nodes.items():
        references = node.find(f"{UA}References")
        assert references is not None, node_id
        for reference in references:
            target = reference.text or ""
            assert target.startswith("i=") or target in nodes, (node_id, target)  # ns=0 or in the file
            assert reference.get("ReferenceType") in aliases, reference.get("ReferenceType")
        if node.tag == f"{UA}UAVariable":
            assert node.get("DataType") in aliases and node.get("ValueRank") in ("-1", "1"), node_id
            assert node.get("AccessLevel") in ("1", "3"), node_id
            typed = [r for r in references if r.get("ReferenceType") == "HasTypeDefinition"]
            assert len(typed) == 1, node_id
    arr = nodes["ns=1;s=MIXER.ARR"]
    assert (arr.get("DataType"), arr.get("ValueRank"), arr.get("ArrayDimensions")) == ("Int32", "1", "3")
    assert nodes["ns=1;s=MIXER.RUN"].get("AccessLevel") == "3"  # %QX: written by clients
    assert nodes["ns=1;s=MIXER.T.ET"].get("AccessLevel") == "1"
    assert {nodes[f"ns=1;i={i}"].get("BrowseName") for i in (2, 3, 4)} == {"1:Run", "1:Stop", "1:Restart"}


async def browse(xml: str) -> dict[str, object]:
    server = asyncua.Server()
    await server.init()
    await server.import_xml(xmlstring=xml)
    ns = await server.get_namespace_index("urn:plclab:tags")
    objects = server.nodes.objects
    plc = await objects.get_child(f"{ns}:PLC")
    mixer = await plc.get_child(f"{ns}:MIXER")
    speed = await mixer.get_child(f"{ns}:SPEED")
    level = await mixer.get_child(f"{ns}:LEVEL")
    return {
        "ns": ns,
        "plc": sorted([(await n.read_browse_name()).Name for n in await plc.get_children()]),
        "mixer": [(await n.read_browse_name()).Name for n in await mixer.get_children()],
        "speed": (await speed.read_data_type_as_variant_type(), speed.nodeid.to_string()),
        "speed_type": (await speed.read_type_definition()).Identifier,
        "speed_eu": await (await speed.get_child("EngineeringUnits")).read_value(),
        "speed_range": await (await speed.get_child("EURange")).read_value(),
        "level_range": await (await level.get_child("EURange")).read_value(),
        "level_children": [(await n.read_browse_name()).Name for n in await level.get_children()],
        "gates_range": await (await (await mixer.get_child(f"{ns}:GATES")).get_child("EURange")).read_value(),
        "arr_dims": await (await mixer.get_child(f"{ns}:ARR")).read_array_dimensions(),
        "et": await (
            await (await mixer.get_child(f"{ns}:T")).get_child(f"{ns}:ET")
        ).read_data_type_as_variant_type(),
    }


def test_a_fresh_asyncua_server_imports_the_nodeset_and_browses_it(tmp_path):
    got = asyncio.run(browse(export(tmp_path)))
    assert got["plc"] == ["MIXER", "Restart", "Run", "Stop", "_PLC", "_TAGS", "_TASK"]
    assert got["mixer"] == ["SPEED", "LEVEL", "ARR", "T", "RUN", "GATES"]
    assert got["gates_range"] == ua.Range(0.0, 10.0)  # an array of a subrange: the elements' range
    assert got["speed"] == (ua.VariantType.Float, f"ns={got['ns']};s=MIXER.SPEED")
    assert got["speed_type"] == ua.ObjectIds.AnalogItemType
    assert got["speed_eu"] == ua.EUInformation(
        NamespaceUri=UNECE_URI, UnitId=unit_id("CMT"), DisplayName=ua.LocalizedText("cm"),
        Description=ua.LocalizedText("centimetre"),
    )  # fmt: skip
    assert got["speed_range"] == ua.Range(-10.0, 10.0)
    # INT(0..100) gives the range; its catalogue unit names a scaled value (x 0.5), not the node's
    assert got["level_range"] == ua.Range(0.0, 100.0) and got["level_children"] == ["EURange"]
    assert got["arr_dims"] == [3] and got["et"] == ua.VariantType.Int32


def test_the_catalogue_takes_a_scaled_range_back_to_raw_values_and_names_a_bad_key(tmp_path):
    path = tmp_path / "p.hmi.toml"
    path.write_text('[display."X"]\nunit = "cm"\nscale = 100.0\nmin = -10.0\nmax = 10.0\n', encoding="utf-8")
    assert read_catalogue(path) == {"X": Engineering("", -0.1, 0.1)}
    assert read_catalogue(tmp_path / "none.hmi.toml") == {}
    path.write_text('[display."X"]\nscale = -100.0\ndeadband = 0.5\n', encoding="utf-8")
    assert read_catalogue(path)["X"].deadband == 0.005  # shown units back to raw, whatever the sign
    path.write_text('[display."X"]\ndeadband = -1\n', encoding="utf-8")
    with pytest.raises(CatalogueError, match=r'display\."X"\.deadband: is a change of 0 or more'):
        read_catalogue(path)
    path.write_text('[display."X"]\nmin = "low"\n', encoding="utf-8")
    with pytest.raises(CatalogueError, match=rf'^{path}: display\."X"\.min: is a number, got \'low\''):
        read_catalogue(path)
