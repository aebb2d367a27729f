#!/usr/bin/env bash
# The system programs the tests run that pip cannot install, as Debian packages (chromium, PostgreSQL, the
# MQTT tests' broker and clients, and protoc, which checks the committed Sparkplug B module against its
# .proto). `make test` calls this before pytest: it installs what is missing when this user may (root,
# or passwordless sudo) and says so in one line; otherwise it stops with the one command to run.
set -euo pipefail

# "program the tests run  Debian package that brings it", one a line; the program may be a pattern
# (the PostgreSQL server lives in /usr/lib/postgresql/VERSION/bin)
needs=(
    "/usr/bin/chromium chromium"
    "/usr/lib/postgresql/*/bin/initdb postgresql"
    "/usr/sbin/mosquitto mosquitto"
    "/usr/bin/mosquitto_sub mosquitto-clients"
    "/usr/bin/protoc protobuf-compiler"
)

missing=()
for need in "${needs[@]}"; do
    read -r program package <<<"$need"
    compgen -G "$program" >/dev/null || missing+=("$package")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
    as_root=(env)
elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    as_root=(sudo -n env)
else
    as_root=()
fi
if [ ${#as_root[@]} -eq 0 ] || ! command -v apt-get >/dev/null; then
    echo "make test: the tests need ${missing[*]}; install it first: sudo apt-get install -y ${missing[*]}" >&2
    exit 1
fi

echo "make test: installing ${missing[*]} (Debian packages the tests need)"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! { "${as_root[@]}" DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
       "${as_root[@]}" DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
           "${missing[@]}"; } >"$log" 2>&1; then
    cat "$log" >&2
    echo "make test: could not install ${missing[*]} (apt-get's output above)" >&2
    exit 1
fi
