#!/usr/bin/env bash
# Runs every shipped deterministic run of hillsim and writes all its outputs under DIR, so that
# a restructuring can prove it changed nothing: run it before and after, then
# `scripts/compare-outputs.py BEFORE AFTER`.
#
# Usage: scripts/shipped-outputs.sh DIR [HILLSIM_BINARY]
# Runs: `hillsim sim` of every offline scenario in scenarios/, `hillsim test` of every scenario
# in scenarios/hsa/ (virtual time and offline, with JUnit, JSON and per-scenario outputs),
# `hillsim demo --fast`, and the `dbc` subcommands over the shipped DBC. Console output and exit
# codes are kept too (stdout.txt, stderr.txt, rc.txt per run).
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/shipped-outputs.sh DIR [HILLSIM_BINARY]}
bin=${2:-target/release/hillsim}
[ -x "$bin" ] || { echo "error: $bin not built (cargo build --release)" >&2; exit 2; }
rm -rf "$out"; mkdir -p "$out"

run() { # run NAME ARGS...: one run, its console and exit code kept
  local name=$1; shift
  mkdir -p "$out/$name"
  "$bin" "$@" >"$out/$name/stdout.txt" 2>"$out/$name/stderr.txt" </dev/null
  echo $? >"$out/$name/rc.txt"
}

for s in scenarios/*.toml; do
  n=$(basename "$s" .toml)
  [ "$n" = truck-9500 ] && continue # a vehicle file, not a scenario
  run "sim-$n" sim "$s" --out "$out/sim-$n/files"
done
run test-virtual test scenarios/hsa/*.toml --virtual \
  --junit "$out/test-virtual/junit.xml" --json "$out/test-virtual/report.json" \
  --out "$out/test-virtual/files"
run test-offline test scenarios/hsa/*.toml --offline \
  --junit "$out/test-offline/junit.xml" --json "$out/test-offline/report.json" \
  --out "$out/test-offline/files"
run test-offline-capable test scenarios/hsa/paper-slow-ramp.toml scenarios/hsa/paper-step-4500.toml scenarios/hsa/safe-step-4500.toml --offline \
  --junit "$out/test-offline-capable/junit.xml" --json "$out/test-offline-capable/report.json" \
  --out "$out/test-offline-capable/files"
run demo-fast demo --fast --out "$out/demo-fast/files"
run dbc-check dbc check dbc/hillsim.dbc --binding dbc/hillsim-binding.toml
run dbc-decode dbc decode dbc/hillsim.dbc 201#0102030405060708 --json
run dbc-encode dbc encode dbc/hillsim.dbc BrakePressure RearBrakePressure=3.5 BrkPrsCounter=3
echo "wrote $out"
