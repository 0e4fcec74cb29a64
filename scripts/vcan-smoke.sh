#!/usr/bin/env bash
# Checks the SocketCAN transport on a real vcan0: builds the test suite (tests/suite/) on the host,
# then, through scripts/vcan-vm.sh (on the host if its kernel has vcan, else in the VM), runs a
# can-utils round trip (cansend -> candump) and the SocketCAN tests (`bus_socketcan::`) with HILLSIM_REQUIRE_VCAN=1, so
# that a test which cannot reach vcan0 fails instead of skipping. Exit status: the tests'.
#
#   scripts/vcan-smoke.sh [--timeout SECS]     (needs root; scripts/vcan-setup.sh first)
set -euo pipefail
cd "$(dirname "$0")/.."

# The test binary's path, from cargo's JSON build messages.
bin=$(cargo test --test suite --no-run --message-format=json 2>/dev/null |
    grep '"name":"suite"' | grep -o '"executable":"[^"]*"' | tail -1 | cut -d'"' -f4)
[ -x "$bin" ] || { echo "vcan-smoke: could not build the test suite" >&2; exit 1; }
echo "vcan-smoke: test binary $bin" >&2

# shellcheck disable=SC2016  # expanded in the guest
exec scripts/vcan-vm.sh "$@" -- sh -c '
    set -e
    out="$VCAN_OUT/smoke-candump.txt"
    candump -L -n 1 vcan0 > "$out" &
    sleep 1
    cansend vcan0 1AB#C0FFEE
    wait
    grep -q " vcan0 1AB#C0FFEE$" "$out" || { echo "vcan-smoke: candump did not see cansend" >&2; exit 1; }
    echo "vcan-smoke: can-utils round trip ok: $(cat "$out")"
    HILLSIM_REQUIRE_VCAN=1 "$1" bus_socketcan:: --test-threads=1 --nocapture
' vcan-smoke "$bin"
