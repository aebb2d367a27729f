#!/usr/bin/env bash
# Node-RED (npm node-red, Apache-2.0) with node-red-contrib-modbus (BSD-3-Clause), the flow runner
# tests/server/test_node_red.py starts with a `plclab tags --format node-red` flow. `make test` calls
# this before pytest, as it calls tools/fuxa.sh: it installs both into the cache folder outside the
# repository ($PLCLAB_CACHE, default ~/.cache/plclab) once and reuses them, and prints the folder of
# Node-RED's red.js. Without node and npm it says so and exits 0 (the test skips).
set -euo pipefail

version=4.1.18  # the last Node-RED for Node.js 20 (5.x needs Node.js 22.9)
modbus=5.23.3  # node-red-contrib-modbus: the last whose dependencies are all in the npm registry
# (from 5.45 it fetches @openp4nr/modbus-serial from dl.cloudsmith.io)
cache="${PLCLAB_CACHE:-$HOME/.cache/plclab}/node-red"
red="$cache/node_modules/node-red/red.js"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    echo "make test: node and npm are not installed: the Node-RED test is skipped" >&2
    exit 0
fi
installed() {  # $1 the package, $2 its version
    grep -q "\"version\": \"$2\"" "$cache/node_modules/$1/package.json" 2>/dev/null
}
if [ ! -f "$red" ] || ! installed node-red "$version" || ! installed node-red-contrib-modbus "$modbus"; then
    echo "make test: installing Node-RED $version and node-red-contrib-modbus $modbus into $cache" >&2
    mkdir -p "$cache"
    log=$(mktemp)
    trap 'rm -f "$log"' EXIT
    if ! npm install --prefix "$cache" --no-audit --no-fund --loglevel=error "node-red@$version" \
        "node-red-contrib-modbus@$modbus" >"$log" 2>&1; then
        cat "$log" >&2
        echo "make test: could not install Node-RED (npm's output above)" >&2
        exit 1
    fi
fi
dirname "$red"
