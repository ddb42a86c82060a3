#!/usr/bin/env bash
# Instructions per `MotionGenerator::step` call, counted by valgrind's callgrind: exact and
# repeatable whatever the machine's load, unlike a timing. `rangedik track` (release) runs the
# stream; callgrind collects inside `rangedik_core::solver::MotionGenerator::step` only, and the
# total over the stream's rows is divided by the rows.
#
#   tools/instructions.sh                       the table: each shipped robot on its example stream
#   tools/instructions.sh ROBOT.toml GOALS.csv [ROWS]   one robot config and goal stream (first ROWS rows)
#   tools/instructions.sh --check               the CI gate: each gate stream's count against the
#                                               figure committed in benches/instructions.tsv; fails
#                                               when one is more than 5 % above it
#   tools/instructions.sh --bless               rewrites benches/instructions.tsv from a fresh count
#   tools/instructions.sh --apps                the eval's paper applications (`rangedik eval
#                                               --quick`, RangedIK runs only: 300 goal poses at
#                                               30 Hz, seed 0) on each eval scene
#
# Needs valgrind (apt-get install valgrind). The counts are of this machine's build: the
# compiler, its flags and libm's variant for the CPU can move them by a little; the gate's 5 %
# is for that.
set -euo pipefail
cd "$(dirname "$0")/.."

figures=benches/instructions.tsv
tolerance_percent=5
# The gate's streams: the first 150 rows of each shipped robot's example stream.
gate_rows=150
gate=(
  "ur5 config/robots/ur5.toml config/examples/ur5_circle.csv"
  "sawyer config/robots/sawyer.toml config/examples/sawyer_circle.csv"
)

command -v valgrind >/dev/null || { echo "instructions.sh: valgrind is not installed" >&2; exit 2; }
# RANGEDIK_BINARY=PATH counts that binary instead of building (an earlier build kept aside, to
# compare before and after a change side by side).
if [ -n "${RANGEDIK_BINARY:-}" ]; then
  binary=$RANGEDIK_BINARY
else
  cargo build --release --locked -q -p rangedik
  binary=target/release/rangedik
fi

# count ROBOT.toml GOALS.csv ROWS: prints the instructions per step (integer).
count() {
  local robot=$1 goals=$2 rows=$3 dir
  dir=$(mktemp -d)
  head -n $((rows + 1)) "$goals" > "$dir/goals.csv"
  local steps
  steps=$(($(wc -l < "$dir/goals.csv") - 1))
  valgrind --tool=callgrind --callgrind-out-file="$dir/out" \
    --toggle-collect='rangedik_core::solver::MotionGenerator::step' \
    "$binary" track --robot "$robot" --goals "$dir/goals.csv" --out "$dir/answers.csv" \
    > "$dir/log" 2>&1 || { cat "$dir/log" >&2; rm -rf "$dir"; return 1; }
  local total
  total=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$dir/log")
  rm -rf "$dir"
  # 0 collected: `step` was not found (renamed, or inlined away): a gate that counts nothing.
  [ -n "$total" ] && [ "$total" -gt 0 ] && [ "$steps" -gt 0 ] || { echo "instructions.sh: no count for $goals (is MotionGenerator::step still a symbol?)" >&2; return 1; }
  echo $((total / steps))
}

# count_eval SCENE.toml APP: prints the instructions per step of the RangedIK runs of one eval
# application (with writing, the obstacle study's RangedIK run too: writing among obstacles).
count_eval() {
  local scene=$1 app=$2 dir
  dir=$(mktemp -d)
  valgrind --tool=callgrind --callgrind-out-file="$dir/out" \
    --toggle-collect='rangedik_core::solver::MotionGenerator::step' \
    "$binary" eval --quick --scene "$scene" --apps "$app" --methods ranged-ik --out "$dir/eval" \
    > "$dir/log" 2>&1 || { cat "$dir/log" >&2; rm -rf "$dir"; return 1; }
  local total steps
  total=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$dir/log")
  # The calls of `step`: the `calls=` lines under each `cfn=` naming it in callgrind's output.
  steps=$(awk '
    /^fn=\([0-9]+\) .*MotionGenerator::step$/ { match($0, /^fn=\([0-9]+\)/); step = substr($0, 5, RLENGTH - 5) }
    /^cfn=/ {
      if (match($0, /^cfn=\([0-9]+\)/)) { id = substr($0, 6, RLENGTH - 6) }
      if ($0 ~ /MotionGenerator::step$/) { step = id }
      current = id
      next
    }
    /^calls=/ && current == step && step != "" { split($1, c, "="); n += c[2] }
    END { print n + 0 }' "$dir/out")
  rm -rf "$dir"
  [ -n "$total" ] && [ "$total" -gt 0 ] && [ "$steps" -gt 0 ] || { echo "instructions.sh: no count for $app" >&2; return 1; }
  echo "$((total / steps)) $steps"
}

case "${1:-}" in
  --apps)
    printf '%-8s %-10s %6s %24s\n' robot app steps instructions_per_step
    for robot in ur5 sawyer; do
      for app in writing spraying wiping filling; do
        read -r n steps <<< "$(count_eval "config/eval/$robot.toml" "$app")"
        printf '%-8s %-10s %6s %24s\n' "$robot" "$app" "$steps" "$n"
      done
    done
    ;;
  --check | --bless)
    [ "$1" = --bless ] && printf '# robot\tstream\trows\tinstructions_per_step\n' > "$figures.new"
    failed=0
    for entry in "${gate[@]}"; do
      read -r name robot goals <<< "$entry"
      n=$(count "$robot" "$goals" "$gate_rows")
      if [ "$1" = --bless ]; then
        printf '%s\t%s\t%s\t%s\n' "$name" "$goals" "$gate_rows" "$n" >> "$figures.new"
        echo "$name: $n instructions per step"
        continue
      fi
      committed=$(awk -F'\t' -v r="$name" '$1 == r { print $4 }' "$figures")
      [ -n "$committed" ] || { echo "instructions.sh: no figure for $name in $figures" >&2; exit 1; }
      limit=$((committed + committed * tolerance_percent / 100))
      change=$(awk -v n="$n" -v c="$committed" 'BEGIN { printf "%+.1f", 100 * (n - c) / c }')
      if [ "$n" -gt "$limit" ]; then
        echo "FAIL $name: $n instructions per step, $change % against the committed $committed (limit +$tolerance_percent %)"
        failed=1
      else
        echo "ok   $name: $n instructions per step, $change % against the committed $committed"
      fi
    done
    if [ "$1" = --bless ]; then
      mv "$figures.new" "$figures"
      echo "wrote $figures: commit it, and say in the commit why the count moved"
    elif [ "$failed" = 1 ]; then
      echo "A tick costs more instructions than the committed figure allows. If that is on purpose" \
        "(a feature that costs what it must), run 'bash tools/instructions.sh --bless' and commit" \
        "$figures with the reason; otherwise find what made the tick dearer" \
        "(valgrind --tool=callgrind, callgrind_annotate)." >&2
      exit 1
    fi
    ;;
  "")
    printf '%-8s %-40s %6s %24s\n' robot stream rows instructions_per_step
    for robot in ur5 sawyer; do
      goals=config/examples/${robot}_circle.csv
      printf '%-8s %-40s %6s %24s\n' "$robot" "$goals" 300 "$(count "config/robots/$robot.toml" "$goals" 300)"
    done
    ;;
  *)
    robot=$1 goals=${2:?usage: tools/instructions.sh ROBOT.toml GOALS.csv [ROWS]} rows=${3:-1000000}
    echo "$(count "$robot" "$goals" "$rows") instructions per step"
    ;;
esac
