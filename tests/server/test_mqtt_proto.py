"""The committed Sparkplug B module (plc_runtime/server/sparkplug_b_pb2.py) is what protoc makes of
plc_runtime/server/sparkplug_b.proto, and the payload's values are encoded as the specification says."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from tests.conftest import REPO

pytest.importorskip("google.protobuf")

from google.protobuf import descriptor_pb2  # noqa: E402

from plc_runtime.server import sparkplug_b_pb2 as spb  # noqa: E402

SERVER = REPO / "plc_runtime" / "server"


@pytest.mark.skipif(shutil.which("protoc") is None, reason="needs protoc (Debian's protobuf-compiler)")
def test_the_committed_module_is_the_compiled_proto(tmp_path):
    subprocess.run(["bash", str(REPO / "tools" / "sparkplug-proto.sh"), str(tmp_path)], check=True)
    made, committed = descriptor_pb2.FileDescriptorProto(), descriptor_pb2.FileDescriptorProto()
    namespace: dict = {}
    exec(compile((tmp_path / "sparkplug_b_pb2.py").read_text(), "fresh", "exec"), namespace)  # noqa: S102
    namespace["DESCRIPTOR"].CopyToProto(made)
    spb.DESCRIPTOR.CopyToProto(committed)
    assert committed == made, "rerun tools/sparkplug-proto.sh after changing sparkplug_b.proto"
    for ext in ("py", "pyi"):
        header = (SERVER / f"sparkplug_b_pb2.{ext}").read_text().splitlines()[0]
        assert header == "# Generated from plc_runtime/server/sparkplug_b.proto by tools/sparkplug-proto.sh"


def test_the_wire_carries_the_specifications_field_numbers():
    """Payload.metrics is field 2, Metric.alias 2, datatype 4, int_value 10 (Sparkplug 3.0, chapter 6)."""
    payload = spb.Payload(seq=7)
    payload.metrics.add(alias=3, datatype=spb.Int16, int_value=65531)
    assert payload.SerializeToString() == bytes.fromhex("12 08 10 03 20 02 50 fb ff 03 18 07")


def test_signed_values_travel_in_twos_complement_and_come_back():
    pytest.importorskip("paho.mqtt")
    from plc_runtime.server.mqtt_process import metric_value, set_value

    for datatype, number, wire in (
        (spb.Int8, -1, 255), (spb.Int16, -5, 65531), (spb.Int32, -2, 2**32 - 2), (spb.Int64, -3, 2**64 - 3),
        (spb.UInt16, 65535, 65535), (spb.Int16, 7, 7),
    ):  # fmt: skip
        metric = spb.Payload.Metric()
        set_value(metric, datatype, number)
        assert getattr(metric, metric.WhichOneof("value")) == wire
        assert metric_value(metric, datatype) == number
    wide = spb.Payload.Metric(int_value=2**32 - 7)  # an Int16 sent in the field's whole 32 bits
    assert metric_value(wide, spb.Int16) == -7
    with pytest.raises(ValueError, match="a BOOL tag takes boolean_value"):
        metric_value(spb.Payload.Metric(int_value=1), spb.Boolean)


def test_seq_and_bdseq_wrap_from_255_to_0():
    pytest.importorskip("paho.mqtt")
    from plc_runtime.server.mqtt_process import Edge
    from plc_runtime.server.mqtt_tags import MqttProcessConfig
    from plc_runtime.server.tagmap import TagSettings

    class Client:  # records the Will; a unit test of the counters needs no broker
        def will_set(self, topic: str, payload: bytes, qos: int, retain: bool) -> None:
            self.will = (topic, spb.Payload.FromString(payload), qos, retain)

    config = MqttProcessConfig("b", 1883, "sparkplug", "g", "e", "c", None, False, None, True, 0.1, {},
                               TagSettings(), -1)  # fmt: skip
    edge = Edge(config, None, Client(), seq=254, bdseq=254)  # type: ignore[arg-type]
    assert [edge.next_seq() for _ in range(3)] == [254, 255, 0]
    edge.on_disconnect(edge.client, None, None, "gone", None)
    edge.on_disconnect(edge.client, None, None, "gone", None)
    topic, death, qos, retain = edge.client.will  # type: ignore[attr-defined]
    assert (topic, qos, retain) == ("spBv1.0/g/NDEATH/e", 1, False)
    assert [(m.name, m.datatype, m.long_value) for m in death.metrics] == [("bdSeq", spb.UInt64, 0)]
    assert not death.HasField("seq")
