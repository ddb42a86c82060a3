#!/usr/bin/env bash
# The recorder's cost on the tick path, side by side: the `load` example (4 clients × 1 kHz, 60 s
# by default) against a release daemon without recording, then with `--record`, alternating
# ROUNDS times; prints each run's JSON line and the recording's size. Needs a quiet machine.
#
#   bash tools/recording_load.sh [SECONDS] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
rounds=${2:-1}
cargo build --release --locked -q -p rangedik -p rangedik-client --examples --bins
dir=$(mktemp -d)
trap 'rm -rf "$dir"; pkill -INT -f "serve --prefix rdk_recload" || true' EXIT
run() { # LABEL [serve args]
  local label=$1
  shift
  local prefix="rdk_recload_$label"
  ./target/release/rangedik serve --prefix "$prefix" "$@" > "$dir/serve-$label.log" 2>&1 &
  local pid=$!
  sleep 1
  local json
  json=$(./target/release/examples/load --clients 4 --rate 1000 --seconds "$seconds" \
    --prefix "$prefix" --daemon-pid "$pid" | tail -n 1)
  kill -INT "$pid"
  wait "$pid" || true
  echo "$label $json"
}
for round in $(seq "$rounds"); do
  run off
  rm -rf "$dir/rec"
  run record --record "$dir/rec"
  bytes=$(du -cb "$dir"/rec/*.mcap | tail -n 1 | cut -f1)
  echo "recorded: $(ls "$dir"/rec/*.mcap | wc -l) files, $bytes bytes for 4 × $seconds session-seconds:" \
    "$((bytes * 60 / (4 * seconds) / 1000)) kB per session-minute"
  for f in "$dir"/rec/*.mcap; do
    ./target/release/rangedik replay "$f" | sed -n 2,3p
  done
done
