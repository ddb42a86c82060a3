#!/usr/bin/env python3
"""Checks, with readers nobody here wrote (PyPI `mcap` and `mcap-protobuf-support`), that every
message of a rangedik session recording's Foxglove channels decodes with the schema the file
gives it, and that the scene holds what README says: a transform per link, joint states, the
robot's capsules (one cylinder and two spheres each), goal boxes, and (when the session had
obstacles) the obstacles.

    python3 tools/check_scene.py RECORDING.mcap... [--look-at] [--obstacles]

Every file must decode and hold the robot's scene; with --look-at (--obstacles) some file must
show a look-at target (obstacles).

Exit status 0 with one summary line per topic, 1 with the reason.
"""

import argparse
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

EXPECTED = {
    "/tf": "foxglove.FrameTransforms",
    "/joint_states": "foxglove.JointStates",
    "/scene/robot": "foxglove.SceneUpdate",
    "/scene/goals": "foxglove.SceneUpdate",
    "/scene/world": "foxglove.SceneUpdate",
}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("files", nargs="+")
    parser.add_argument("--look-at", action="store_true", help="expect a look-at target and cone")
    parser.add_argument("--obstacles", action="store_true", help="expect obstacles")
    args = parser.parse_args()

    total = {"look_at": 0, "obstacles": 0}
    for path in args.files:
        rc = check(path, total)
        if rc:
            return rc
    problems = []
    if args.look_at and total["look_at"] == 0:
        problems.append("a look-at target")
    if args.obstacles and total["obstacles"] == 0:
        problems.append("obstacles")
    if problems:
        print(f"no file shows {problems}")
        return 1
    return 0


def check(path: str, total: dict) -> int:
    counts: Counter = Counter()
    seen = {"capsules": 0, "links": 0, "goal_boxes": 0, "look_at": 0, "obstacles": 0, "joints": 0}
    print(path)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            if channel.topic in EXPECTED:
                schema = summary.schemas[channel.schema_id]
                if schema.name != EXPECTED[channel.topic] or schema.encoding != "protobuf":
                    print(f"{channel.topic}: schema {schema.name} ({schema.encoding})")
                    return 1
        for schema, channel, message, decoded in reader.iter_decoded_messages(
            topics=list(EXPECTED)
        ):
            counts[channel.topic] += 1
            if channel.topic == "/tf":
                seen["links"] = max(seen["links"], len(decoded.transforms))
                assert all(t.parent_frame_id == "world" for t in decoded.transforms)
            elif channel.topic == "/joint_states":
                seen["joints"] = max(seen["joints"], len(decoded.joints))
            elif channel.topic == "/scene/robot":
                for e in decoded.entities:
                    assert e.frame_locked and len(e.cylinders) == 1 and len(e.spheres) == 2, e
                    seen["capsules"] += 1
            elif channel.topic == "/scene/goals":
                for e in decoded.entities:
                    if e.id.startswith("goal/"):
                        assert len(e.cubes) == 1
                        seen["goal_boxes"] += 1
                    elif e.id == "look_at":
                        assert len(e.spheres) == 1 and len(e.cylinders) == 1
                        seen["look_at"] += 1
            elif channel.topic == "/scene/world":
                seen["obstacles"] = max(seen["obstacles"], len(decoded.entities))
    for topic in EXPECTED:
        print(f"  {topic}: {counts[topic]} messages decoded ({EXPECTED[topic]})")
    print("  scene: " + ", ".join(f"{k} {v}" for k, v in seen.items()))
    problems = [t for t in ("/tf", "/joint_states", "/scene/robot", "/scene/goals") if counts[t] == 0]
    problems += [k for k in ("capsules", "links", "goal_boxes", "joints") if seen[k] == 0]
    if problems:
        print(f"  missing: {problems}")
        return 1
    total["look_at"] += seen["look_at"]
    total["obstacles"] += seen["obstacles"]
    return 0


if __name__ == "__main__":
    sys.exit(main())
