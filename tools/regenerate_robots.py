#!/usr/bin/env python3
"""Regenerate the capsules and self-collision pairs of config/robots with `rangedik robot init`.

    tools/regenerate_robots.py [--rangedik BIN] [--check] [ROBOT ...]

For each robot (default: ur5, sawyer, panda), `robot init` runs on config/robots/ROBOT.urdf (whose
<collision> geometry is the published description's, grafted by tools/graft_collision.py; see
config/robots/meshes/README.md) with the config's base and tip, and its `[self_collision]` and
`[[capsule]]` sections replace those of config/robots/ROBOT.toml; everything else there (its
header, q0, the published acceleration limits, `[camera]`) is kept. With --check, nothing is
written and the exit status says whether the configs are what init makes (CI runs it).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "config", "robots")




def sections(text):
    """The text before `[self_collision]`, and the sections after the last capsule."""
    start = text.index("\n[self_collision]")
    rest = text[start + 1:]
    # The tables after the capsules (e.g. [camera]), with the comment block above each.
    tail = ""
    m = re.search(r"\n((?:#[^\n]*\n)*)\[(?!self_collision\]|\[capsule\]\])", rest)
    if m:
        tail = rest[m.start() + 1:]
    return text[:start + 1], tail


def generated(binary, robot, header):
    base = re.search(r'^base_link = "([^"]+)"', header, re.M).group(1)
    tips = re.findall(r'"([^"]+)"', re.search(r"^ee_links = \[(.*)\]", header, re.M).group(1))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, robot + ".toml")
        command = [binary, "robot", "init", os.path.join(CONFIG, robot + ".urdf"), "--out", out, "--base", base]
        for tip in tips:
            command += ["--tip", tip]
        log = subprocess.run(command, check=True, capture_output=True, text=True).stderr
        print(log.strip(), file=sys.stderr)
        text = open(out).read()
    start = text.index("[self_collision]")
    return "# Capsules and pairs below: written by `rangedik robot init` (tools/regenerate_robots.py).\n" + text[start:]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--rangedik", default=os.path.join(ROOT, "target", "release", "rangedik"))
    parser.add_argument("--check", action="store_true")
    parser.add_argument("robots", nargs="*", default=["ur5", "sawyer", "panda"])
    args = parser.parse_args()
    stale = []
    for robot in args.robots:
        path = os.path.join(CONFIG, robot + ".toml")
        text = open(path).read()
        header, tail = sections(text)
        header = re.sub(r"# Capsules and pairs below: written by[^\n]*\n$", "", header)
        new = header + generated(args.rangedik, robot, header) + ("\n" + tail if tail else "")
        if new != text:
            stale.append(robot)
            if not args.check:
                open(path, "w").write(new)
    if args.check and stale:
        sys.exit("not what robot init makes: %s (run tools/regenerate_robots.py)" % ", ".join(stale))
    print("regenerated: %s" % (", ".join(stale) or "nothing changed"), file=sys.stderr)


if __name__ == "__main__":
    main()
