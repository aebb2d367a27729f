#!/usr/bin/env bash
# Compile plc_runtime/server/sparkplug_b.proto into the committed sparkplug_b_pb2.py and .pyi with
# protoc (Debian's protobuf-compiler), each under a header saying so. Run it after changing the
# .proto; tests/server/test_mqtt_proto.py fails while the committed module differs from what this makes.
# With an argument: write into that folder instead (the test's check).
set -euo pipefail
cd "$(dirname "$0")/../plc_runtime/server"
out=${1:-.}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
protoc --proto_path=. --python_out="$work" --pyi_out="$work" sparkplug_b.proto
for ext in py pyi; do
    {
        echo "# Generated from plc_runtime/server/sparkplug_b.proto by tools/sparkplug-proto.sh"
        echo "# ($(protoc --version), protoc --python_out --pyi_out). Do not edit: change the .proto and rerun it."
        cat "$work/sparkplug_b_pb2.$ext"
    } >"$out/sparkplug_b_pb2.$ext"
done
