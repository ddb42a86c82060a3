"""The Python snippets of README.md and docs/clients.md as a program: a UR5 pose solved once,
then a goal with a joint range streamed, a setting changed and the telemetry read, against a
daemon on the default prefix. Each line of the snippets is here, in order
(tools/doc_blocks.py checks it and runs this)."""
import math, rangedik
with rangedik.Client(prefix="rangedik") as client, client.open_session("ur5") as session:
    answer = session.solve([0.45, 0.11, 0.45], [-0.7071068, 0.7071068, 0, 0],
                           tolerances=[0, 0, 0, 0, 0, math.inf], chain=0, timeout=0.01)
    print(answer.status, answer.joints, answer.solve_time_ns, answer.pose_errors)
    goal = rangedik.Goal().pose(0, [0.45, 0.11, 0.45], [-0.7071068, 0.7071068, 0, 0]).joint_range(5, -1, 1, 0)
    session.send(goal); answer = session.wait(timeout=0.01)      # or poll()
    session.configure(weights={"jerk": 2.0}, budget_us=800, solver="newton")
    session.telemetry(timeout=0)                                  # subscribes; a sample per 100 ms of ticks
    for _ in range(300):
        session.solve([0.45, 0.11, 0.45], [-0.7071068, 0.7071068, 0, 0], chain=0, timeout=0.1)
    telemetry = session.telemetry()                               # a dict, or None if no sample came
    print(telemetry["latency_p99_ns"], telemetry["deadline_misses"], telemetry["task_losses"])
