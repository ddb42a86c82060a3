"""Fixtures: a real rangedik daemon per test module, on a prefix of its own.

The daemon binary is $RANGEDIK_BIN, else the workspace's target/release/rangedik, else
target/debug/rangedik (build it first: `cargo build --release -p rangedik`).
"""

import os
import pathlib
import subprocess
import time

import pytest

import rangedik

ROOT = pathlib.Path(__file__).resolve().parents[2]


def daemon_binary() -> str:
    env = os.environ.get("RANGEDIK_BIN")
    if env:
        return env
    for profile in ("release", "debug"):
        candidate = ROOT / "target" / profile / "rangedik"
        if candidate.exists():
            return str(candidate)
    raise RuntimeError("no rangedik binary: set RANGEDIK_BIN or run `cargo build --release -p rangedik`")


class Daemon:
    def __init__(self, prefix: str, *args: str):
        self.prefix = prefix
        self.process = subprocess.Popen(
            [daemon_binary(), "serve", "--prefix", prefix, *args],
            stdout=subprocess.DEVNULL,
            env={**os.environ, "RUST_LOG": "warn"},
        )
        deadline = time.monotonic() + 20
        while True:
            try:
                with rangedik.Client(prefix) as client:
                    client.robots()
                return
            except rangedik.Error:
                if self.process.poll() is not None:
                    raise RuntimeError(f"the daemon exited with {self.process.returncode}")
                if time.monotonic() > deadline:
                    self.stop()
                    raise RuntimeError("the daemon did not come up within 20 s")
                time.sleep(0.05)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


_counter = 0


def unique_prefix() -> str:
    global _counter
    _counter += 1
    return f"rdk_py_{os.getpid()}_{_counter}"


@pytest.fixture(scope="module")
def daemon():
    d = Daemon(unique_prefix())
    yield d
    d.stop()


@pytest.fixture
def session(daemon):
    with rangedik.Client(daemon.prefix) as client, client.open_session("ur5") as s:
        yield s
