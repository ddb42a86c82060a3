#!/usr/bin/env python3
"""Regenerate config/robots/fitted/ROBOT.toml with `rangedik robot init`.

    tools/regenerate_robots.py [--rangedik BIN] [--check] [ROBOT ...]

For each robot (default: ur5, sawyer, panda), `robot init` runs on config/robots/ROBOT.urdf (whose
<collision> geometry is the published description's, grafted by tools/graft_collision.py; see
config/robots/meshes/README.md) with the shipped config's base and tip. The fitted config is the
shipped config/robots/ROBOT.toml with its `[self_collision]` and `[[capsule]]` sections replaced
by init's; everything else (q0, the published acceleration limits, `[camera]`) is kept. With
--check, nothing is written and the exit status says whether the files are what init makes.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "config", "robots")


FITTED = """# %(robot)s with capsules fitted by `rangedik robot init` to the published collision meshes of
# ../%(robot)s.urdf (../meshes/README.md: sources, licences), each holding every vertex of its link
# (`rangedik robot check` reports the fit). Written by tools/regenerate_robots.py from
# ../%(robot)s.toml, whose q0, acceleration limits and camera it keeps; README's Robots section
# compares the two.
"""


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
    os.makedirs(os.path.join(CONFIG, "fitted"), exist_ok=True)
    for robot in args.robots:
        header, tail = sections(open(os.path.join(CONFIG, robot + ".toml")).read())
        header = FITTED % {"robot": robot} + header[header.index("name = "):]
        header = header.replace('urdf = "%s.urdf"' % robot, 'urdf = "../%s.urdf"' % robot)
        new = header + generated(args.rangedik, robot, header) + ("\n" + tail if tail else "")
        path = os.path.join(CONFIG, "fitted", robot + ".toml")
        text = open(path).read() if os.path.exists(path) else ""
        if new != text:
            stale.append(robot)
            if not args.check:
                open(path, "w").write(new)
    if args.check and stale:
        sys.exit("not what robot init makes: %s (run tools/regenerate_robots.py)" % ", ".join(stale))
    print("regenerated: %s" % (", ".join(stale) or "nothing changed"), file=sys.stderr)


if __name__ == "__main__":
    main()
