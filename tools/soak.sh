#!/usr/bin/env bash
# Soak: the release daemon on its defaults, N clients × RATE Hz for SECONDS (default 4 × 1 kHz ×
# 10 min), through the load example in soak mode: 0 lost answers, and after the first minute the
# daemon's RSS grows < 1 MiB and its threads, file descriptors and /dev/shm files do not grow
# (the example exits non-zero otherwise). Prints the example's output; the last line is JSON.
#
#   bash tools/soak.sh [SECONDS] [CLIENTS] [RATE] [debug|release]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
clients=${2:-4}
rate=${3:-1000}
profile=${4:-release}
flag=$([ "$profile" = release ] && echo --release || true)
cargo build --locked $flag -p rangedik -p rangedik-client --example load --bins >&2
bin=target/$profile
prefix="rdk_soak_$$"
"$bin/rangedik" serve --prefix "$prefix" 2>/dev/null &
daemon=$!
trap 'kill "$daemon" 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  "$bin/examples/load" --prefix "$prefix" --clients 1 --rate 10 --seconds 0.1 >/dev/null 2>&1 && break
  sleep 0.1
done
"$bin/examples/load" --prefix "$prefix" --clients "$clients" --rate "$rate" --seconds "$seconds" \
  --daemon-pid "$daemon" --soak
