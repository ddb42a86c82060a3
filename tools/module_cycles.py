#!/usr/bin/env python3
"""Module import cycles inside each crate of the workspace.

For every crate (a Cargo.toml under server/, client-sdk/, client-c/, client-python/), each file
under src/ is a module (`a/b.rs` and `a/b/mod.rs` are `a::b`; `lib.rs` and `main.rs` the crate
root). A module uses another when its non-test code names `crate::x::…` (in a `use` or in a
path) or, for a child module, `super::x`. A module's use of its own descendants or of the root
is not a dependency edge (a parent declares its children; the root re-exports). The strongly
connected components of more than one module are the cycles: printed, and the exit status is 1
if there is any.

    python3 tools/module_cycles.py          # every crate
    python3 tools/module_cycles.py --edges  # and each crate's edges
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def crates():
    for toml in sorted(ROOT.glob("**/Cargo.toml")):
        rel = toml.relative_to(ROOT)
        if rel.parts[0] in ("target", "fuzz") or toml.parent == ROOT:
            continue
        if (toml.parent / "src").is_dir():
            yield toml.parent


def module_name(src: Path, file: Path) -> str:
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts[-1] == "mod":
        parts.pop()
    if parts in (["lib"], ["main"]):
        return ""
    if parts and parts[0] == "bin":
        return ""
    return "::".join(parts)


def strip_tests_and_comments(text: str) -> str:
    # Drop `#[cfg(test)] mod … { … }` blocks by brace matching, then line comments.
    out, i = [], 0
    pattern = re.compile(r"#\[cfg\(test\)\]\s*(pub\s+)?mod\s+\w+\s*\{")
    while True:
        m = pattern.search(text, i)
        if not m:
            out.append(text[i:])
            break
        out.append(text[i : m.start()])
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        i = j
    return re.sub(r"//[^\n]*", "", "".join(out))


def edges_of(crate: Path):
    src = crate / "src"
    files = [f for f in src.rglob("*.rs") if "bin" not in f.relative_to(src).parts[:1]]
    modules = {module_name(src, f): f for f in files}
    names = set(modules)
    edges = {m: set() for m in names}

    def resolve(path: str) -> str:
        # The longest known module that prefixes `path`.
        parts = path.split("::")
        for k in range(len(parts), 0, -1):
            candidate = "::".join(parts[:k])
            if candidate in names:
                return candidate
        return ""

    for module, file in modules.items():
        text = strip_tests_and_comments(file.read_text())
        # `crate::a::{b, c}` and `crate::a::b`
        for m in re.finditer(r"\bcrate::([A-Za-z_][\w:]*)(::\{([^}]*)\})?", text):
            base = m.group(1).rstrip(":")
            targets = [base]
            if m.group(3):
                targets = [base + "::" + t.strip().split(" ")[0] for t in m.group(3).split(",") if t.strip()]
            for t in targets:
                dep = resolve(t)
                if dep and dep != module and not dep.startswith(module + "::") and module != "":
                    edges[module].add(dep)
        if module and "::" in module:
            parent = module.rsplit("::", 1)[0]
            for m in re.finditer(r"\bsuper::([A-Za-z_]\w*)", text):
                dep = resolve(parent + "::" + m.group(1))
                if dep and dep != module and dep != parent:
                    edges[module].add(dep)
    return edges


def cycles(edges):
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main():
    show_edges = "--edges" in sys.argv
    found = 0
    for crate in crates():
        edges = edges_of(crate)
        name = crate.relative_to(ROOT)
        if show_edges:
            for m in sorted(edges):
                if m and edges[m]:
                    print(f"{name}: {m} -> {', '.join(sorted(edges[m]))}")
        for component in cycles(edges):
            found += 1
            print(f"CYCLE in {name}: {' <-> '.join(component)}")
    if found:
        sys.exit(1)
    print("no module cycles")


if __name__ == "__main__":
    main()
