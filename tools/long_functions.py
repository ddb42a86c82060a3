#!/usr/bin/env python3
"""Non-test Rust functions longer than a limit (default 80 lines), workspace-wide.

A function is counted from its `fn` line to its closing brace (braces matched outside strings,
chars and comments); functions inside `#[cfg(test)]` modules, under `tests/`, `benches/`,
`examples/` or `fuzz/` are left out. Prints `lines path:line name`, longest first; exit status
1 if any is over the limit with `--check`.

    python3 tools/long_functions.py [--limit N] [--check]
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SKIP_DIRS = {"target", "tests", "benches", "examples", "fuzz", ".git"}


def code_only(text: str) -> str:
    """The text with comments, strings and chars blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"' or (c == "r" and re.match(r'r#*"', text[i:])):
            m = re.match(r'r(#*)"', text[i:])
            if m:
                end = '"' + m.group(1)
                j = text.find(end, i + len(m.group(0)))
                j = n if j < 0 else j + len(end)
            else:
                j = i + 1
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "'" and re.match(r"'(\\.[^']*|[^\\'])'", text[i:]):
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            out.append(" " * len(m.group(0)))
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def test_ranges(code: str):
    ranges = []
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(pub\s+)?mod\s+\w+\s*\{", code):
        depth, j = 1, m.end()
        while j < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[j], 0)
            j += 1
        ranges.append((m.start(), j))
    return ranges


def functions(path: Path):
    code = code_only(path.read_text())
    tests = test_ranges(code)
    for m in re.finditer(r"\bfn\s+(\w+)", code):
        if any(a <= m.start() < b for a, b in tests):
            continue
        # The body: the first `{` after the signature (a `;` first means no body).
        j = m.end()
        depth_paren = 0
        while j < len(code):
            ch = code[j]
            if ch in "(<[":
                depth_paren += 1
            elif ch in ")>]" and not (ch == ">" and code[j - 1] == "-"):  # `->` opens nothing
                depth_paren -= 1
            elif ch == ";" and depth_paren <= 0:
                j = -1
                break
            elif ch == "{" and depth_paren <= 0:
                break
            j += 1
        if j < 0 or j >= len(code):
            continue
        depth, k = 1, j + 1
        while k < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[k], 0)
            k += 1
        start_line = code.count("\n", 0, m.start()) + 1
        end_line = code.count("\n", 0, k) + 1
        yield end_line - start_line + 1, start_line, m.group(1)


def main():
    limit = 80
    if "--limit" in sys.argv:
        limit = int(sys.argv[sys.argv.index("--limit") + 1])
    long = []
    for path in sorted(ROOT.rglob("*.rs")):
        rel = path.relative_to(ROOT)
        if SKIP_DIRS & set(rel.parts):
            continue
        for lines, line, name in functions(path):
            if lines > limit:
                long.append((lines, f"{rel}:{line}", name))
    for lines, where, name in sorted(long, reverse=True):
        print(f"{lines:5} {where} {name}")
    print(f"{len(long)} non-test functions over {limit} lines")
    if "--check" in sys.argv and long:
        sys.exit(1)


if __name__ == "__main__":
    main()
