#!/usr/bin/env bash
# All the tests: the Rust workspace (unit, property, integration against the real daemon, the C
# ABI from Rust), then the C, C++ and Python clients against a real daemon
# (tools/test-clients.sh: CMake, AddressSanitizer, a fresh venv with pip install).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --locked
bash tools/test-clients.sh debug
