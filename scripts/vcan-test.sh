#!/usr/bin/env bash
# The vcan tests: `hillsim run` on a real SocketCAN vcan0, driven and watched by clients
# nobody here wrote (can-utils, python-can, cantools). CI runs this after `cargo test`.
#
#   scripts/vcan-test.sh [CASE...]     (as root; default: every case)
#
# Cases (what each checks: scripts/vcan/check.py):
#   cycle-times      candump for 5 s: 0x200..0x203 at their GenMsgCycleTime (mean period
#                    within 1 % skipped slots plus the edges' lateness, p99 within one cycle
#                    plus 20 ms), `cantools decode` decodes every frame, SimTime stays 0
#   closed-loop      a python-can ECU (scripts/vcan/ecu_closed_loop.py) plays the engine ramp
#                    and the paper's brake law; x(t) against `hillsim sim` of the same scenario
#   malformed-flood  cansend frames of wrong length, unknown and extended IDs, then cangen at
#                    full rate for 10 s: the plant's counters equal what candump saw sent, and
#                    PlantState keeps its cycle
#   link-down        `ip link set vcan0 down` for 2 s, then up: the plant survives, resumes
#                    publishing within the 1 s retry, counts each send due while down as
#                    failed, and the reconnect
#   sigterm          exit status 0; the --log holds every frame candump saw, ends with '\n'
#
# Steps: installs what it needs (scripts/vcan-setup.sh: QEMU, Debian's kernel, can-utils,
# virtme-ng; python-can and cantools into a venv under target/), builds the release binary on
# the host, records every case inside ONE boot of the VM (scripts/vcan-vm.sh; directly on
# the host where its kernel has vcan) with scripts/vcan/guest.sh, then judges each case on
# the host. Records and logs: target/vcan-out/cases/<case>/, the guest's log
# target/vcan-out/guest.log. Prints PASS or FAIL per case and a last line `N passed, M failed`.
# Exit status: 0 if every case passed, 1 otherwise.
# Environment: HILLSIM_VCAN_TIMEOUT (default 480 s) bounds the VM run, boot included.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"

log() { echo "vcan-test: $*" >&2; }

all_cases=(cycle-times closed-loop malformed-flood link-down sigterm hsa-tests)
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=("${all_cases[@]}")
for c in "${cases[@]}"; do
    case " ${all_cases[*]} " in
        *" $c "*) ;;
        *) log "unknown case $c (cases: ${all_cases[*]})"; exit 2 ;;
    esac
done

start=$(date +%s)

# 1. Tools: the VM (skipped by vcan-setup.sh itself when all is there), python-can, cantools.
if [ "$(id -u)" -eq 0 ]; then
    scripts/vcan-setup.sh
else
    log "not root: skipping scripts/vcan-setup.sh (the VM needs its tools already installed)"
fi
PYTHON_CAN_VERSION="${PYTHON_CAN_VERSION:-4.6.1}"
CANTOOLS_VERSION="${CANTOOLS_VERSION:-45.1.0}"
venv="$repo/target/vcan-venv"
mkdir -p target
if [ ! -x "$venv/bin/python" ]; then
    if ! python3 -m venv "$venv" >/dev/null 2>&1; then
        log "python3 -m venv failed: installing python3-venv"
        rm -rf "$venv"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            python3-venv >/dev/null
        python3 -m venv "$venv"
    fi
fi
if ! "$venv/bin/python" -c "import can, cantools; assert can.__version__ == '$PYTHON_CAN_VERSION'" \
    >/dev/null 2>&1; then
    log "installing python-can $PYTHON_CAN_VERSION and cantools $CANTOOLS_VERSION into $venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        "python-can==$PYTHON_CAN_VERSION" "cantools==$CANTOOLS_VERSION" </dev/null
fi
py="$venv/bin/python"
# The guest resolves no shims: give it the interpreter's real path.
py_real="$("$py" -c 'import sys; print(sys.executable)')"

# 2. The binary, built on the host (compiling inside the emulated guest is very slow).
cargo build --release --quiet
hillsim="$repo/target/release/hillsim"
[ -x "$hillsim" ] || { log "no $hillsim after cargo build"; exit 1; }
"$hillsim" run --help >/dev/null 2>&1 || log "warning: '$hillsim run --help' failed: has \`hillsim run\` landed?"

# 3. Record every case in one boot.
out="$repo/target/vcan-out"
cases_dir="$out/cases"
mkdir -p "$cases_dir"
for c in "${cases[@]}"; do rm -rf "${cases_dir:?}/$c"; done
log "recording ${#cases[@]} cases on vcan0 (one VM boot where the host has no vcan); host load" \
    "average $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores (timing in the guest suffers from it)"
set +e
scripts/vcan-vm.sh --timeout "${HILLSIM_VCAN_TIMEOUT:-480}" -- \
    bash "$repo/scripts/vcan/guest.sh" "$hillsim" "$py_real" "$cases_dir" "${cases[@]}" \
    >"$out/guest.log" 2>&1
vm_rc=$?
set -e
if [ "$vm_rc" -ne 0 ]; then
    log "the recording run exited with status $vm_rc; last lines of $out/guest.log:"
    tail -n 20 "$out/guest.log" >&2
fi

# 4. Judge each case (on the host).
passed=0
failed=0
if [ "$vm_rc" -ne 0 ]; then
    echo "FAIL recording: scripts/vcan-vm.sh exited with status $vm_rc (see $out/guest.log)"
    failed=1
fi
for c in "${cases[@]}"; do
    if "$py" scripts/vcan/check.py "$c" "$cases_dir/$c" --repo "$repo" --hillsim "$hillsim" \
        >"$cases_dir/$c.result" 2>&1; then
        passed=$((passed + 1))
    else
        failed=$((failed + 1))
    fi
    cat "$cases_dir/$c.result"
done
log "took $(($(date +%s) - start)) s; records in $cases_dir"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
