#!/usr/bin/env bash
# The suite as `make test` runs it, in two parts: every test not marked `realtime` spread over one
# worker process per CPU (pytest-xdist; the tests of one module share a worker and its fixtures,
# so the demo's tests on its fixed ports take turns), then the `realtime` tests (long holds on the
# wall clock) one after another on a machine left to them. Both parts always run; the exit status
# is the first failure's. pytest's 5 (no test collected) is not a failure.
# Usage: tools/pytest.sh PYTHON [pytest arguments...]
set -u
python=$1
shift
status=0
part() {
    "$python" -m pytest "$@"
    local rc=$?
    if [ "$rc" -ne 0 ] && [ "$rc" -ne 5 ] && [ "$status" -eq 0 ]; then
        status=$rc
    fi
}
part -n auto --dist loadscope -m "not realtime" "$@"
part -m realtime "$@"
exit "$status"
