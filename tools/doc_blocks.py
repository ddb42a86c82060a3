#!/usr/bin/env python3
"""The commands and code of README.md and the guides, run, so that the documents cannot drift
from the code.

Every fenced block of shell, Rust, C, C++, Python or TOML in README.md and docs/*.md carries a
mark on the line before it, an HTML comment that GitHub does not show:

    <!-- ci: run -->                a shell block: run by `bash -euo pipefail` from the top of the
                                    repository, with target/PROFILE on PATH (so `rangedik` is the
                                    binary built here)
    <!-- ci: run with daemon -->    the same while `rangedik serve` serves the default prefix
    <!-- ci: serve -->              a shell block that serves until Ctrl-C: started, waited for
                                    until the daemon says it serves, then interrupted (SIGINT); it
                                    must exit 0
    <!-- ci: in PATH -->            code: each of its lines is in PATH, in the same order (leading
                                    blanks aside); an example PATH (client-*/examples/) is built
                                    by the tests and run here against a daemon, another document
                                    (a block shown twice) runs there
    <!-- ci: save as NAME -->       a file: written to NAME (for the blocks after it, and `then`)
    <!-- ci: not run: WHY -->       said why; printed in every run

and options after the mode, separated by `;`:

    A => B           replace A by B in the block before it runs (placeholders made real)
    without A: WHY   leave out the block's lines that hold A, with why (printed)
    while: COMMAND   (serve) a command run while the block serves; it must exit 0
    then: COMMAND    a command run after the block; it must exit 0

A block without a mark fails the run. Blocks run in document order and share what they write;
what the run made at the top of the repository (new files and directories) is removed at the
end. In a debug run (the default) `cargo run --release` runs as `cargo run`, client-c's CMake
builds the library in cargo's dev profile and `pip install ./client-python` builds in the dev
profile (MATURIN_PEP517_ARGS): the commands are the documents', the build profile is the tests'.

docs/ICEORYX2_NOTES.md is left out: it is a crib sheet of iceoryx2's own API for developers,
quoted from its sources, not a guide to rangedik.

    python3 tools/doc_blocks.py [--list] [--profile debug|release] [--only DOC]...

(`--only docs/commands.md` runs that document's blocks alone; every mark is checked anyway.)

The examples need RDK_DOCS_CMAKE_BUILD (a CMake build of client-c with its examples: the C and
C++ programs) and RDK_DOCS_PYTHON (a Python with the rangedik package); tools/test-clients.sh
gives both.
"""

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LEFT_OUT = {"docs/ICEORYX2_NOTES.md"}
LANGUAGES = {
    "sh": "shell",
    "bash": "shell",
    "shell": "shell",
    "console": "shell",
    "rust": "rust",
    "c": "c",
    "cpp": "cpp",
    "c++": "cpp",
    "python": "python",
    "py": "python",
    "toml": "toml",
}
MARK = re.compile(r"^<!--\s*ci:\s*(.*?)\s*-->$")
FENCE = re.compile(r"^(\s*)```\s*([A-Za-z0-9_+-]*)")
SERVING = "daemon serving"
TIMEOUT = 900


@dataclass
class Block:
    path: str
    line: int
    language: str
    text: str
    mark: str | None
    mode: str = ""
    argument: str = ""
    replace: list = field(default_factory=list)
    without: list = field(default_factory=list)
    during: str | None = None
    then: str | None = None

    def where(self) -> str:
        return f"{self.path}:{self.line}"


def documents() -> list[Path]:
    docs = sorted((ROOT / "docs").glob("*.md"))
    return [ROOT / "README.md"] + [d for d in docs if str(d.relative_to(ROOT)) not in LEFT_OUT]


def blocks_of(path: Path) -> list[Block]:
    """The fenced blocks of a document in a language of LANGUAGES, each with its mark."""
    lines = path.read_text().split("\n")
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, info = i, m.group(2).lower()
        j = i + 1
        while j < len(lines) and not lines[j].strip().startswith("```"):
            j += 1
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        mark = MARK.match(lines[k].strip()) if k >= 0 else None
        if info in LANGUAGES:
            out.append(
                Block(
                    path=str(path.relative_to(ROOT)),
                    line=start + 1,
                    language=LANGUAGES[info],
                    text="\n".join(lines[start + 1 : j]) + "\n",
                    mark=mark.group(1) if mark else None,
                )
            )
        i = j + 1
    return out


def parse_mark(b: Block) -> str | None:
    """Fills the block's mode and options from its mark; the problem, if any."""
    if b.mark is None:
        return "no <!-- ci: ... --> mark on the line before it"
    parts = [p.strip() for p in b.mark.split(";")]
    head = parts[0]
    for mode in ("run with daemon", "run", "serve", "in ", "save as ", "not run:"):
        if head == mode.strip() or (mode.endswith((" ", ":")) and head.startswith(mode)):
            b.mode = mode.strip().rstrip(":")
            b.argument = head[len(mode) :].strip()
            break
    else:
        return f"unknown mark {head!r}"
    for p in parts[1:]:
        if "=>" in p:
            a, c = p.split("=>", 1)
            b.replace.append((a.strip(), c.strip()))
        elif p.startswith("without ") and ":" in p:
            b.without.append(p[len("without ") :].split(":", 1)[0].strip())
        elif p.startswith("while:"):
            b.during = p[len("while:") :].strip()
        elif p.startswith("then:"):
            b.then = p[len("then:") :].strip()
        else:
            return f"unknown option {p!r}"
    if b.mode in ("run", "run with daemon", "serve") and b.language != "shell":
        return f"{b.mode} is for shell blocks, not {b.language}"
    if b.mode == "in" and not (ROOT / b.argument).is_file():
        return f"{b.argument} is not a file"
    if b.mode == "not run" and not b.argument:
        return "not run without a reason"
    return None


def lines_in(block: str, file: str) -> str | None:
    """None if each non-blank line of `block` is a line of `file`, in order (blanks at the
    start aside); else the first that is not."""
    have = [l.strip() for l in (ROOT / file).read_text().split("\n")]
    k = 0
    for line in block.split("\n"):
        want = line.strip()
        if not want:
            continue
        while k < len(have) and have[k] != want:
            k += 1
        if k == len(have):
            return want
        k += 1
    return None


class Runner:
    def __init__(self, profile: str):
        self.profile = profile
        self.scratch = Path(tempfile.mkdtemp(prefix="rdk_docs_"))
        self.env = dict(os.environ)
        self.env["PATH"] = f"{ROOT / 'target' / profile}:{self.env['PATH']}"
        self.env["SCRATCH"] = str(self.scratch)
        self.env.pop("RUST_LOG", None)  # the daemon says it serves at info
        if profile == "debug":
            self.env["MATURIN_PEP517_ARGS"] = "--profile dev"
        self.daemon: subprocess.Popen | None = None
        self.daemon_log: Path | None = None

    def rewrite(self, b: Block) -> str:
        lines = [l for l in b.text.split("\n") if not any(w in l for w in b.without)]
        text = "\n".join(lines)
        for a, c in b.replace:
            text = text.replace(a, c)
        if self.profile == "debug":
            text = text.replace("cargo run --release", "cargo run")
            text = text.replace("cmake -S client-c ", "cmake -S client-c -DRANGEDIK_CARGO_PROFILE=debug ")
        return text

    def start(self, command: list[str] | str, log: Path) -> subprocess.Popen:
        """Starts `command` (a shell script if a string) in its own process group, its output
        to `log`, and waits until it says it serves."""
        out = open(log, "w")
        argv = ["bash", "-euo", "pipefail", "-c", command] if isinstance(command, str) else command
        p = subprocess.Popen(
            argv, cwd=ROOT, env=self.env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
        )
        deadline = time.monotonic() + TIMEOUT
        while SERVING not in log.read_text():
            if p.poll() is not None:
                raise RuntimeError(f"exited {p.returncode} before serving:\n{tail(log)}")
            if time.monotonic() > deadline:
                stop(p)
                raise RuntimeError(f"not serving after {TIMEOUT} s:\n{tail(log)}")
            time.sleep(0.1)
        return p

    def start_daemon(self) -> None:
        self.daemon_log = self.scratch / "daemon.log"
        binary = str(ROOT / "target" / self.profile / "rangedik")
        self.daemon = self.start([binary, "serve"], self.daemon_log)

    def stop_daemon(self) -> None:
        if self.daemon is not None:
            code = stop(self.daemon)
            self.daemon = None
            if code != 0:
                raise RuntimeError(f"the daemon exited {code}:\n{tail(self.daemon_log)}")

    def shell(self, script: str, what: str) -> None:
        r = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", script],
            cwd=ROOT,
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=TIMEOUT,
        )
        for line in r.stdout.rstrip("\n").split("\n")[-3:]:
            print(f"      | {line}")
        if r.returncode != 0:
            raise RuntimeError(f"{what} exited {r.returncode}:\n{r.stdout[-3000:]}")

    def run(self, b: Block) -> None:
        script = self.rewrite(b)
        if b.mode == "run":
            self.shell(script, "the block")
        elif b.mode == "run with daemon":
            self.start_daemon()
            try:
                self.shell(script, "the block")
            finally:
                self.stop_daemon()
        elif b.mode == "serve":
            log = self.scratch / f"serve-{b.line}.log"
            p = self.start(script, log)
            try:
                if b.during:
                    self.shell(b.during, "while: " + b.during)
            finally:
                code = stop(p)
            print(f"      | {tail(log, 1)}")
            if code != 0:
                raise RuntimeError(f"exited {code} after SIGINT:\n{tail(log)}")
        elif b.mode == "save as":
            (ROOT / b.argument).write_text(script)
        if b.then:
            self.shell(b.then, "then: " + b.then)

    def example(self, file: str) -> list[str] | str:
        """How to run the example `file`."""
        p = Path(file)
        if file.startswith("client-sdk/examples/"):
            return [str(ROOT / "target" / self.profile / "examples" / p.stem)]
        if file.startswith("client-c/examples/"):
            build = os.environ.get("RDK_DOCS_CMAKE_BUILD")
            if not build:
                raise RuntimeError("RDK_DOCS_CMAKE_BUILD is not set (a CMake build of client-c)")
            return [str(Path(build) / f"{p.stem}_{p.suffix[1:]}")]
        if file.startswith("client-python/examples/"):
            python = os.environ.get("RDK_DOCS_PYTHON")
            if not python:
                raise RuntimeError("RDK_DOCS_PYTHON is not set (a Python with rangedik)")
            return [python, str(ROOT / file)]
        raise RuntimeError(f"no way to run {file}")


def stop(p: subprocess.Popen) -> int:
    """Interrupts a process group as Ctrl-C would and waits for it; its exit status."""
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    return p.returncode


def tail(path: Path | None, n: int = 20) -> str:
    if path is None or not path.exists():
        return ""
    return "\n".join(path.read_text().rstrip("\n").split("\n")[-n:])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--list", action="store_true", help="list the blocks and their marks only")
    ap.add_argument("--profile", default="debug", choices=["debug", "release"])
    ap.add_argument("--only", action="append", default=[], help="run only this document's blocks")
    args = ap.parse_args()

    blocks = [b for d in documents() for b in blocks_of(d)]
    problems = []
    for b in blocks:
        why = parse_mark(b)
        if why is None and b.mode == "in":
            missing = lines_in(b.text, b.argument)
            if missing is not None:
                why = f"its line {missing!r} is not in {b.argument} (in order)"
        if why:
            problems.append(f"{b.where()}: {why}")
    if args.list or problems:
        for b in blocks:
            print(f"{b.where():<28} {b.language:<7} {b.mark}")
    if problems:
        print("\n".join(["doc_blocks: the documents and the code disagree:"] + problems), file=sys.stderr)
        return 1
    if args.list:
        return 0

    if args.only:
        blocks = [b for b in blocks if b.path in args.only]
    before = set(os.listdir(ROOT))
    runner = Runner(args.profile)
    failed = []
    try:
        for b in blocks:
            label = f"{b.where()} {b.language} [{b.mark}]"
            if b.mode == "not run":
                print(f"  not run {label}")
                continue
            if b.mode == "in":
                print(f"  ok      {label}: its lines are in {b.argument}")
                continue
            for w in b.without:
                print(f"  without {w!r} in {b.where()}")
            t = time.monotonic()
            try:
                runner.run(b)
                print(f"  ok      {label} ({time.monotonic() - t:.1f} s)")
            except (RuntimeError, subprocess.TimeoutExpired) as e:
                print(f"  FAILED  {label}: {e}")
                failed.append(b.where())
        examples = sorted({b.argument for b in blocks if b.mode == "in" and "/examples/" in b.argument})
        if examples:
            runner.start_daemon()
            try:
                for file in examples:
                    t = time.monotonic()
                    try:
                        command = runner.example(file)
                        r = subprocess.run(
                            command, cwd=ROOT, env=runner.env, capture_output=True, text=True, timeout=120
                        )
                        last = (r.stdout + r.stderr).rstrip("\n").split("\n")[-1]
                        if r.returncode != 0:
                            raise RuntimeError(f"exited {r.returncode}:\n{r.stdout}{r.stderr}")
                        print(f"  ok      {file} ran ({time.monotonic() - t:.1f} s): {last[:100]}")
                    except (RuntimeError, subprocess.TimeoutExpired) as e:
                        print(f"  FAILED  {file}: {e}")
                        failed.append(file)
            finally:
                runner.stop_daemon()
    finally:
        runner.stop_daemon()
        for name in set(os.listdir(ROOT)) - before:
            target = ROOT / name
            shutil.rmtree(target) if target.is_dir() and not target.is_symlink() else target.unlink()
        shutil.rmtree(runner.scratch, ignore_errors=True)
    if failed:
        print(f"doc_blocks: {len(failed)} failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    print(f"doc_blocks: {len(blocks)} blocks of {len(documents())} documents: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
