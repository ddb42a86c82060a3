#!/usr/bin/env bash
# The load table of benches/README: `load` against a release daemon on its defaults, for
# N = 1, 2, 4, 8, 16 clients × the client wait strategies, each run followed by `floor` (the same
# pacing with no daemon, no IPC and no solver, its work per request set to the daemon's own p50
# time of that run), so every row carries the machine's floor measured next to it.
#
#   bash tools/load_table.sh [SECONDS] [--spread]     (default 10 s per run; WAITS="hybrid" for
#   some of the client waits only)
#
# Prints one Markdown row per run and keeps the JSON lines in target/load_table.jsonl.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-10}
spread=${2:-}
prefix="rangedik_table_$$"
cargo build --release --locked -p rangedik --bin rangedik \
    -p rangedik-client --example load --example floor --example solve_once
bin=target/release
out=target/load_table.jsonl
: >"$out"

"$bin/rangedik" serve --prefix "$prefix" >target/load_table.daemon.log 2>&1 &
daemon=$!
trap 'kill -INT $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    "$bin/examples/solve_once" "$prefix" >/dev/null 2>&1 && break || sleep 0.2
done

echo "| client wait | clients | p50 | p99 | p99.9 | max | deadline misses | lost | skipped | daemon CPU | in the daemon p50 / p99 | floor p50 | floor p99 | floor p99.9 | floor misses |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for wait in ${WAITS:-hybrid block spin}; do
    for n in 1 2 4 8 16; do
        load=$("$bin/examples/load" --clients "$n" --rate 1000 --seconds "$seconds" \
            --prefix "$prefix" --wait "$wait" --daemon-pid "$daemon" $spread | tail -1)
        work=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["daemon_p50_us"])' "$load")
        floor=$("$bin/examples/floor" --clients "$n" --rate 1000 --seconds "$seconds" \
            --work-us "$work" $spread | tail -1)
        echo "$load" >>"$out"
        echo "$floor" >>"$out"
        python3 - "$load" "$floor" <<'EOF'
import json, sys
l, f = json.loads(sys.argv[1]), json.loads(sys.argv[2])
ticks = l["clients"] * l["rate_hz"] * l["seconds"]
us = lambda v: f"{v:.1f} µs" if v < 1000 else f"{v / 1000:.2f} ms"
print(f"| {l['wait']} | {l['clients']} | {us(l['p50_us'])} | {us(l['p99_us'])} | {us(l['p999_us'])} "
      f"| {us(l['max_us'])} | {l['deadline_misses']} ({100 * l['deadline_misses'] / ticks:.2f} %) "
      f"| {l['lost']} | {l['skipped']} | {l['daemon_cpu_percent']} % "
      f"| {l['daemon_p50_us']:.1f} / {l['daemon_p99_us']:.1f} µs "
      f"| {us(f['p50_us'])} | {us(f['p99_us'])} | {us(f['p999_us'])} | {f['deadline_misses']} |")
EOF
    done
done
