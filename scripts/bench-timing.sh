#!/usr/bin/env bash
# Timing benchmark of the real-time core, on the host, no CAN needed: the plant node as
# `hillsim run` runs it, on the in-process bus.
#
#   scripts/bench-timing.sh [--seconds N] [--priority P] [--spin-us S]
#
# Runs, one after another in the same invocation, each for N seconds (default 60) at 1 kHz:
#   1. cyclictest (rt-tests) at 1000 us, normal priority
#   2. the plant node, normal priority, --transmit tick (messages sent by the physics thread)
#   3. the plant node, normal priority, --transmit thread (a transmit thread of its own)
#   4. cyclictest at 1000 us, SCHED_FIFO P (default 80), memory locked
#   5. the plant node with --rt-priority P, --transmit tick
#   6. the plant node with --rt-priority P, --transmit thread
#   7. the baseline: the plant stepped from a plain tokio::time::interval of 1 ms
# Runs 2, 3, 5 and 6 also measure the period error of the plant's 10 ms messages and the
# latency from an input frame arriving (sent by a stimulus node at random phases) to the tick
# that applies it. Prints one table (p50/p99/p99.9/max in us), the two transmit modes side by
# side, and the load average before and after. Needs root for SCHED_FIFO (says so when
# refused).
set -euo pipefail

secs=60
prio=80
spin_us=100
while [[ $# -gt 0 ]]; do
    case "$1" in
    --seconds) secs="$2"; shift 2 ;;
    --priority) prio="$2"; shift 2 ;;
    --spin-us) spin_us="$2"; shift 2 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "bench-timing.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
if ! [[ "$secs" =~ ^[0-9]+$ && "$secs" -ge 1 ]]; then
    echo "bench-timing.sh: --seconds must be a whole number >= 1, got '$secs'" >&2
    exit 2
fi

cd "$(dirname "$0")/.."

if ! command -v cyclictest >/dev/null; then
    echo "== installing rt-tests (cyclictest)"
    if [[ $(id -u) -ne 0 ]]; then
        echo "bench-timing.sh: cyclictest missing and not root: apt-get install rt-tests" >&2
        exit 1
    fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests >/dev/null
fi

echo "== building (release)"
cargo build --release --quiet --example rt_timing
bin=target/release/examples/rt_timing

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# cyclictest's histogram (one line per microsecond: "us count") to a ROW line.
cyclic_row() {
    local name="$1" file="$2"
    awk -v name="$name" '
        /^[0-9]+[ \t]+[0-9]+/ { n = $1 + 0; c[n] += $2; total += $2; if (n > top) top = n }
        /^# Histogram Overflows:/ { over = $4 + 0 }
        /^# Max Latencies:/ { max = $4 + 0 }
        END {
            all = total + over
            split("0.5 0.99 0.999", q, " ")
            for (i = 1; i <= 3; i++) {
                want = q[i] * all; acc = 0; p[i] = ">" top
                for (v = 0; v <= top; v++) { acc += c[v]; if (acc >= want) { p[i] = v; break } }
            }
            printf "ROW|%s|wake-up latency|%d|%s|%s|%s|%s\n", name, all, p[1], p[2], p[3], max
        }' "$file"
}

# Total and steal jiffies of all CPUs (steal: time the hypervisor ran something else).
cpu_jiffies() { awk '/^cpu / { t = 0; for (i = 2; i <= NF; i++) t += $i; print t, $9 }' /proc/stat; }

hist_us=20000
read -r jif_before steal_before < <(cpu_jiffies)
load_before=$(uptime)
echo "== load before: $load_before"

echo "== 1/7 cyclictest -i1000 (normal priority), ${secs}s"
cyclictest -q -t1 -i1000 -D"$secs" -h"$hist_us" >"$out/ct-normal.txt"
cyclic_row "cyclictest" "$out/ct-normal.txt" >"$out/rows.txt"

# hillsim_run STEP LABEL FILE ARGS...: one run of the plant node, its ROW lines kept.
hillsim_run() {
    local step="$1" label="$2" file="$3"; shift 3
    echo "== $step $label, ${secs}s"
    "$bin" physics --seconds "$secs" --spin-us "$spin_us" --label "$label" "$@" | tee "$out/$file" | grep -v '^ROW' || true
    grep '^ROW' "$out/$file" >>"$out/rows.txt"
}

hillsim_run 2/7 "hillsim tick" hs-tick.txt --transmit tick
hillsim_run 3/7 "hillsim thread" hs-thread.txt --transmit thread

echo "== 4/7 cyclictest -i1000 -p$prio -m, ${secs}s"
if cyclictest -q -m -t1 -p"$prio" -i1000 -D"$secs" -h"$hist_us" >"$out/ct-rt.txt"; then
    cyclic_row "cyclictest -p$prio" "$out/ct-rt.txt" >>"$out/rows.txt"
else
    echo "WARNING: cyclictest -p$prio failed (not permitted?); no row for it"
fi

hillsim_run 5/7 "hillsim -p$prio tick" hs-rt-tick.txt --rt-priority "$prio" --transmit tick
hillsim_run 6/7 "hillsim -p$prio thread" hs-rt-thread.txt --rt-priority "$prio" --transmit thread

echo "== 7/7 plain tokio::time::interval(1 ms), ${secs}s"
"$bin" tokio-interval --seconds "$secs" >"$out/tokio.txt"
grep '^ROW' "$out/tokio.txt" >>"$out/rows.txt"

load_after=$(uptime)
read -r jif_after steal_after < <(cpu_jiffies)
steal_pct=$(awk -v a="$steal_after" -v b="$steal_before" -v ja="$jif_after" -v jb="$jif_before" \
    'BEGIN { d = ja - jb; printf "%.1f", (d > 0 ? 100 * (a - b) / d : 0) }')
echo
echo "== results: 1 kHz, ${secs} s per run, $(nproc) cores, kernel $(uname -r)"
echo "   load before: ${load_before#*load average: }   after: ${load_after#*load average: }   steal: ${steal_pct} % of CPU time"
echo "   goal: lateness p99 <= 20 us, p99.9 <= 100 us; period error p99 <= 50 us; input on the next tick"
printf '%-28s %-32s %8s %10s %10s %10s %10s\n' run metric count "p50 us" "p99 us" "p99.9 us" "max us"
while IFS='|' read -r _ run metric count p50 p99 p999 max; do
    printf '%-28s %-32s %8s %10s %10s %10s %10s\n' "$run" "$metric" "$count" "$p50" "$p99" "$p999" "$max"
done <"$out/rows.txt"
echo
echo "== transmit modes side by side (p50 / p99 / p99.9 / max, us): tick = sent by the physics"
echo "   thread right after its tick; thread = a transmit thread of its own"
side_by_side() {
    local tick="$1" thread="$2"
    awk -F'|' -v a="$tick" -v b="$thread" '
        $2 == a { k[$3] = 1; order[++n] = $3; A[$3] = $5 " / " $6 " / " $7 " / " $8 }
        $2 == b { B[$3] = $5 " / " $6 " / " $7 " / " $8 }
        END {
            printf "%-34s %-34s %-34s\n", "metric", a, b
            for (i = 1; i <= n; i++) printf "%-34s %-34s %-34s\n", order[i], A[order[i]], B[order[i]]
        }' "$out/rows.txt"
}
side_by_side "hillsim tick" "hillsim thread"
echo
side_by_side "hillsim -p$prio tick" "hillsim -p$prio thread"
echo
echo "cyclictest reports its wake-up latency in whole us (sleep only); hillsim's tick lateness is"
echo "wake time minus deadline after a ${spin_us} us spin; the tokio row is lateness against the"
echo "instant each interval tick was scheduled for."
