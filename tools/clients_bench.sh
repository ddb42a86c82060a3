#!/usr/bin/env bash
# The round trip from Rust, C++ and Python to one release daemon, one after the other in the
# same run: each paces a UR5 circle at RATE Hz for SECONDS (absolute-deadline sleeps), with the
# wait strategy WAIT. Prints each client's JSON line (p50/p99/p99.9/max µs, deadline misses).
#
#   bash tools/clients_bench.sh [SECONDS] [RATE] [WAIT]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
rate=${2:-1000}
wait_strategy=${3:-hybrid}
cargo build --release --locked -p rangedik -p rangedik-client --example load --bins >&2
work=$(mktemp -d)
prefix="rdk_bench_$$"
target/release/rangedik serve --prefix "$prefix" 2>/dev/null &
daemon=$!
trap 'kill "$daemon" 2>/dev/null || true; rm -rf "$work"' EXIT
cmake -S client-c -B "$work/build" -DRANGEDIK_CARGO_PROFILE=release >/dev/null
cmake --build "$work/build" -j 2 >/dev/null
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q ./client-python >&2
for _ in $(seq 1 100); do
  target/release/examples/load --prefix "$prefix" --clients 1 --rate 10 --seconds 0.1 >/dev/null 2>&1 && break
  sleep 0.1
done
echo "rust:   $(target/release/examples/load --prefix "$prefix" --clients 1 --rate "$rate" \
  --seconds "$seconds" --wait "$wait_strategy" | tail -n 1)"
echo "cpp:    $("$work/build/servo_loop" --prefix "$prefix" --rate "$rate" --seconds "$seconds" \
  --wait "$wait_strategy" | tail -n 1)"
echo "python: $("$work/venv/bin/python" client-python/examples/circle.py --prefix "$prefix" \
  --rate "$rate" --seconds "$seconds" --wait "$wait_strategy" | tail -n 1)"
