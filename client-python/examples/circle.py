"""Track a 5 cm circle with a UR5 at a fixed rate, pacing with absolute deadlines, and print
the round trip's percentiles.

    python examples/circle.py [--prefix rangedik] [--rate 1000] [--seconds 5] [--wait hybrid]
"""

import argparse
import json
import math
import time

import numpy as np

import rangedik

START = (0.4869, 0.10915, 0.431859)
DOWN = (-math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)
SPIN_FREE = (0.0, 0.0, 0.0, 0.0, 0.0, math.inf)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--prefix", default="rangedik")
    parser.add_argument("--robot", default="ur5")
    parser.add_argument("--rate", type=float, default=1000.0)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--wait", choices=["spin", "hybrid", "block"], default="hybrid")
    args = parser.parse_args()

    period = 1.0 / args.rate
    ticks = int(args.seconds * args.rate)
    round_trips = np.empty(ticks)
    misses = 0
    with rangedik.Client(args.prefix) as client, client.open_session(args.robot) as session:
        session.set_wait(args.wait)
        print(f"session {session.id} on {session.robot}: {session.dof} joints")
        start = time.perf_counter()
        deadline = start
        for k in range(ticks):
            deadline += period
            theta = 2 * math.pi * 0.5 * (k * period)
            goal = (START[0], START[1] + 0.05 * (math.cos(theta) - 1), START[2] + 0.05 * math.sin(theta))
            sent = time.perf_counter()
            answer = session.solve(goal, DOWN, SPIN_FREE, timeout=0.1)
            answered = time.perf_counter()
            if answer.status == "rejected":
                raise SystemExit(f"goal rejected: {answer.error}")
            round_trips[k] = (answered - sent) * 1e6
            misses += answered - sent > period  # the answer took longer than a period
            deadline = max(deadline, answered)  # behind: no catching up with a burst
            pause = deadline - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
        last = answer
    p50, p99, p999 = np.percentile(round_trips, [50, 99, 99.9])
    print(
        f"circle.py: {ticks} ticks at {args.rate:.0f} Hz, round trip p50 {p50:.1f} us, p99 {p99:.1f} us, "
        f"p99.9 {p999:.1f} us, max {round_trips.max():.1f} us, deadline misses {misses}, "
        f"last status {last.status}, position error {np.linalg.norm(last.pose_errors[0, :3]) * 1e3:.4f} mm"
    )
    print(json.dumps({"client": "python", "ticks": ticks, "rate_hz": args.rate, "p50_us": round(p50, 2),
                      "p99_us": round(p99, 2), "p999_us": round(p999, 2),
                      "max_us": round(float(round_trips.max()), 2), "deadline_misses": misses}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
