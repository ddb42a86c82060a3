#!/usr/bin/env python3
"""Copy the <collision> elements of a published URDF into one of ours, link by link.

    tools/graft_collision.py SOURCE.urdf TARGET.urdf MESH_DIR [LINK ...]

For each link of TARGET that SOURCE has (or only the LINKs given), SOURCE's <collision>
elements are inserted into TARGET's <link> (a self-closing <link/> is opened), and their mesh
files are copied into MESH_DIR as LINK.EXT (LINK_k.EXT for a second mesh), with the filename
made relative to TARGET. TARGET's joints, limits and comments are untouched, so its kinematics
stay what they were; `rangedik robot init TARGET` then fits capsules to the grafted geometry.
Links of TARGET that already hold a <collision> are left alone. SOURCE's mesh paths must be
relative to SOURCE (the fixtures' are: see tests/fixtures/robots/README.md).
"""
import os
import re
import shutil
import sys
import xml.etree.ElementTree as ET


def main():
    source, target, mesh_dir = sys.argv[1:4]
    only = set(sys.argv[4:])
    src_root = ET.parse(source).getroot()
    text = open(target).read()
    os.makedirs(mesh_dir, exist_ok=True)
    rel_dir = os.path.relpath(mesh_dir, os.path.dirname(os.path.abspath(target)))
    grafted = []
    for link in src_root.findall("link"):
        name = link.get("name")
        collisions = link.findall("collision")
        if not collisions or (only and name not in only):
            continue
        m = re.search(r'<link name="%s"\s*(/?)>' % re.escape(name), text)
        if not m:
            continue
        if not m.group(1) and "<collision" in text[m.end():text.index("</link>", m.end())]:
            continue
        parts = []
        for k, c in enumerate(collisions):
            for mesh in c.iter("mesh"):
                path = os.path.join(os.path.dirname(source), mesh.get("filename"))
                ext = os.path.splitext(path)[1]
                copy = "%s%s%s" % (name, "" if k == 0 else "_%d" % k, ext)
                shutil.copyfile(path, os.path.join(mesh_dir, copy))
                mesh.set("filename", "%s/%s" % (rel_dir, copy))
            c.tail = None
            parts.append("    " + ET.tostring(c, encoding="unicode").strip())
        body = "\n".join(parts)
        if m.group(1):
            text = text[:m.start()] + '<link name="%s">\n%s\n  </link>' % (name, body) + text[m.end():]
        else:
            text = text[:m.end()] + "\n" + body + text[m.end():]
        grafted.append(name)
    open(target, "w").write(text)
    print("%s: collision geometry on %s" % (target, ", ".join(grafted)))


if __name__ == "__main__":
    main()
