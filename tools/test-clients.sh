#!/usr/bin/env bash
# The C, C++ and Python clients against a real daemon:
#   1. CMake from this checkout (client-c/ at the top): the C ABI test with AddressSanitizer, the
#      same test on the shared library, and servo_loop (1 kHz, read/update/write);
#   2. `cmake --install`, then client-c/examples as a consumer through
#      find_package(rangedik CONFIG REQUIRED), and again through add_subdirectory;
#   3. a fresh venv, `pip install ./client-python`, mypy's stubtest of the type stubs, the pytest
#      suite and examples/circle.py;
#   4. a recording daemon (--record) for the camera and moving-obstacle examples, its files'
#      Foxglove scene decoded by PyPI's mcap and mcap-protobuf-support (tools/check_scene.py);
#   5. every command and code block of README.md and the guides (tools/doc_blocks.py), the C, C++
#      and Python ones from the builds above.
# Needs cmake, g++ and python3 (with venv); as root with apt, missing cmake and g++ are installed.
#
#   bash tools/test-clients.sh [debug|release]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
profile=${1:-debug}
flag=$([ "$profile" = release ] && echo --release || true)

for tool in cmake g++; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      apt-get install -y cmake g++ >/dev/null || { apt-get update >/dev/null && apt-get install -y cmake g++ >/dev/null; }
    else
      echo "test-clients: $tool is missing (apt-get install cmake g++)" >&2
      exit 1
    fi
  fi
done

work=$(mktemp -d)
prefix="rdk_clients_$$"
daemon=
cleanup() {
  [ -n "$daemon" ] && kill "$daemon" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

echo "== the daemon ($profile)"
cargo build --locked $flag -p rangedik --bins
"target/$profile/rangedik" serve --prefix "$prefix" 2>"$work/daemon.log" &
daemon=$!

echo "== C and C++: CMake from the checkout (abi_test under AddressSanitizer)"
cmake -S client-c -B "$work/build" -DRANGEDIK_CARGO_PROFILE="$profile" -DRANGEDIK_ASAN=ON >/dev/null
cmake --build "$work/build" -j 2
ok=0
for _ in $(seq 1 100); do
  if "$work/build/abi_test" "$prefix" >"$work/abi.log" 2>&1; then ok=1; break; fi
  grep -q "check failed\|AddressSanitizer" "$work/abi.log" && break
  sleep 0.2
done
cat "$work/abi.log"
[ "$ok" = 1 ] || { echo "abi_test failed" >&2; exit 1; }
"$work/build/abi_test_shared" "$prefix"
timeout 120 "$work/build/servo_loop" --prefix "$prefix" --seconds 2 | tail -n 2

echo "== C++: installed package through find_package, and add_subdirectory"
cmake --install "$work/build" --prefix "$work/install" >/dev/null
cmake -S client-c/examples -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/install" >/dev/null
cmake --build "$work/consumer" -j 2 >/dev/null
timeout 120 "$work/consumer/servo_loop" --prefix "$prefix" --seconds 1 --wait block | tail -n 1
cmake -S client-c/examples -B "$work/subdir" -DRANGEDIK_SOURCE_DIR="$root/client-c" \
  -DRANGEDIK_CARGO_PROFILE="$profile" >/dev/null
cmake --build "$work/subdir" -j 2 >/dev/null
timeout 120 "$work/subdir/servo_loop" --prefix "$prefix" --seconds 1 --wait spin | tail -n 1

echo "== Python: pip install ./client-python into a fresh venv, pytest, circle.py"
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q --upgrade pip >/dev/null
# A debug run builds the extension in cargo's dev profile (maturin's PEP 517 arguments): the
# release build with LTO takes minutes on two cores; what is tested is the same code.
if [ "$profile" = debug ]; then export MATURIN_PEP517_ARGS="--profile dev"; fi
"$work/venv/bin/pip" install -q ./client-python pytest mypy
# The stubs against the built module, and the example type-checked against the stubs.
(cd "$work" && "$work/venv/bin/python" -m mypy.stubtest rangedik._rangedik)
"$work/venv/bin/python" -m mypy client-python/examples/circle.py
(cd client-python && RANGEDIK_BIN="$root/target/$profile/rangedik" \
  timeout 600 "$work/venv/bin/python" -m pytest -q tests)
timeout 120 "$work/venv/bin/python" client-python/examples/circle.py --prefix "$prefix" --seconds 2 \
  | tail -n 2

kill -TERM "$daemon"
wait "$daemon"
daemon=
echo "clients: ok"

echo "== recorded scenes, decoded by PyPI's mcap and mcap-protobuf-support (tools/check_scene.py)"
cargo build --locked $flag -p rangedik-client --examples
"target/$profile/rangedik" serve --prefix "${prefix}_rec" --record "$work/recordings" 2>"$work/daemon_rec.log" &
daemon=$!
ok=0
for _ in $(seq 1 100); do
  if timeout 120 "target/$profile/examples/camera_look_at" "${prefix}_rec" > "$work/camera.log" 2>&1; then ok=1; break; fi
  sleep 0.2
done
tail -n 1 "$work/camera.log"
[ "$ok" = 1 ] || { echo "camera_look_at failed" >&2; exit 1; }
timeout 120 "target/$profile/examples/moving_obstacle" "${prefix}_rec" 1 | tail -n 1
kill -TERM "$daemon"
wait "$daemon"
daemon=
"$work/venv/bin/pip" install -q mcap mcap-protobuf-support
"$work/venv/bin/python" tools/check_scene.py "$work"/recordings/*.mcap --look-at --obstacles
echo "scenes: ok"

echo "== the commands and code of README.md and the guides (tools/doc_blocks.py)"
RDK_DOCS_CMAKE_BUILD="$work/build" RDK_DOCS_PYTHON="$work/venv/bin/python" \
  python3 tools/doc_blocks.py --profile "$profile"
