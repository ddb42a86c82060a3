"""The Python client against a real daemon: names and shapes of the API, answers, errors."""

import math
import os
import signal
import time

import numpy as np
import pytest

import rangedik
from conftest import Daemon, unique_prefix

START = [0.4869, 0.10915, 0.431859]
DOWN = [-math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0]
SPIN_FREE = [0, 0, 0, 0, 0, math.inf]


def test_robots_and_session_facts(daemon):
    with rangedik.Client(prefix=daemon.prefix) as client:
        assert "ur5" in client.robots()
        with client.open_session("ur5") as s:
            assert s.dof == 6 and s.robot == "ur5" and s.id > 0
            assert len(s.joint_names) == 6 and len(s.end_effectors) == 1
            assert s.lower.dtype == np.float64 and s.lower.shape == (6,)
            assert np.all(s.lower < s.upper)
            assert np.all((s.lower <= s.q0) & (s.q0 <= s.upper))
        assert s.closed


def test_solve_converges_inside_the_limits(session):
    goal = [START[0], START[1], START[2] + 0.02]
    for _ in range(200):
        answer = session.solve(goal, DOWN, tolerances=SPIN_FREE, timeout=1.0)
        assert isinstance(answer.joints, np.ndarray) and answer.joints.dtype == np.float64
        assert answer.joints.shape == (6,)
        assert np.all(np.isfinite(answer.joints))
        assert np.all((session.lower <= answer.joints) & (answer.joints <= session.upper))
    assert answer.status == "converged"
    assert answer.pose_errors.shape == (1, 6)
    assert np.linalg.norm(answer.pose_errors[0, :3]) < 1e-4
    assert answer.goals_held == [[True] * 6]
    assert answer.solve_time_ns > 0 and answer.error is None and not answer.deadline_missed
    # numpy arrays and tuples are sequences too; the defaults are chain 0, exact, 10 ms.
    answer = session.solve(np.array(goal), tuple(DOWN), np.array(SPIN_FREE), chain=0, timeout=1.0)
    assert answer.status in ("converged", "iteration_cap", "budget")


def test_rejected_goals_are_answers_and_bad_arguments_are_value_errors(session):
    answer = session.solve(START, [0, 0, 0, 2], timeout=1.0)
    assert answer.status == "rejected" and answer.error == "non_unit_quaternion"
    assert np.all(np.isfinite(answer.joints))
    with pytest.raises(ValueError, match="NaN"):
        session.solve([math.nan, 0, 0], DOWN)
    with pytest.raises(ValueError, match="3 values"):
        session.solve([0, 0], DOWN)
    with pytest.raises(ValueError, match="tolerance"):
        session.solve(START, DOWN, tolerances=[0, 0, -1, 0, 0, 0])
    with pytest.raises(ValueError, match="end effector"):
        session.solve(START, DOWN, chain=1)
    with pytest.raises(ValueError, match="timeout"):
        session.solve(START, DOWN, timeout=0)
    with pytest.raises(ValueError, match="joints"):
        session.reset([0.0] * 5)
    with pytest.raises(ValueError, match="unknown task"):
        session.configure(weights={"nope": 1.0})
    with pytest.raises(ValueError, match="wait"):
        session.set_wait("sometimes")


def test_full_goals_stream_with_send_poll_and_wait(session):
    goal = (
        rangedik.Goal()
        .ranges(0, START, DOWN, [-0.01, -0.01, 0, 0, 0, -math.inf], [0.01, 0.01, 0, 0, 0, math.inf],
                [0, 0, math.nan, math.nan, math.nan, math.nan])
        .joint_range(5, -1.0, 1.0, 0.0)
    )
    sequence = session.send(goal)
    with pytest.raises(rangedik.Error, match="in flight"):
        session.send(goal)
    deadline = time.monotonic() + 5
    while (answer := session.poll()) is None:
        assert time.monotonic() < deadline
    assert answer.sequence == sequence and answer.status != "rejected"
    with pytest.raises(rangedik.Error, match="no goal update"):
        session.poll()
    goal.timestamp_ns = 1_000_000_000
    session.send(goal)
    assert session.wait(timeout=1.0).status != "rejected"
    goal.timestamp_ns = 1_001_000_000
    assert session.solve_goal(goal, timeout=1.0).status != "rejected"
    goal.timestamp_ns = 5  # back in time
    answer = session.solve_goal(goal, timeout=1.0)
    assert (answer.status, answer.error) == ("rejected", "bad_time_step")
    # The UR5 config has a camera: a look-at goal reports its angle, a goal without one NaN.
    look = rangedik.Goal().pose(0, START, DOWN, SPIN_FREE).look_at([0.8, 0.1, 0.0])
    look.timestamp_ns = 1_002_000_000
    answer = session.solve_goal(look, timeout=1.0)
    assert answer.status != "rejected" and 0 <= answer.look_at_angle <= math.pi
    look.look_at(None).timestamp_ns = 1_003_000_000
    assert math.isnan(session.solve_goal(look, timeout=1.0).look_at_angle)
    bad = rangedik.Goal().pose(0, START, DOWN).look_at([math.nan, 0, 0])
    bad.timestamp_ns = 1_004_000_000
    answer = session.solve_goal(bad, timeout=1.0)
    assert (answer.status, answer.error) == ("rejected", "bad_look_at")


def test_configure_reset_wait_and_telemetry(session):
    with pytest.raises(rangedik.RefusedError, match="jerk"):
        session.configure(weights={"jerk": -1.0})
    session.configure(
        weights={"jerk": 2.0},
        losses={"position": {"c": 0.01, "a1": 1.0, "a2": 30.0, "m": 2, "n": 60, "one_sided_width": 0.1}},
        budget_us=800.0,
        solver="newton",
        max_iterations=50,
    )
    session.reset(list(session.q0))
    for wait in ("spin", "block", "hybrid"):
        session.set_wait(wait)
        assert session.solve(START, DOWN, SPIN_FREE, timeout=1.0).status != "rejected"
    deadline = time.monotonic() + 10
    telemetry = None
    while telemetry is None or telemetry["answers"] < 50:
        session.solve(START, DOWN, SPIN_FREE, timeout=1.0)
        telemetry = session.telemetry(timeout=0) or telemetry
        assert time.monotonic() < deadline, "no telemetry"
    assert set(telemetry["task_losses"]) == set(rangedik.TASKS)
    assert sum(telemetry["status_counts"].values()) <= telemetry["answers"]
    assert 0 < telemetry["latency_p50_ns"] <= telemetry["latency_max_ns"]
    assert telemetry["record_drops"] == 0  # the test daemon does not record


def test_errors_carry_the_daemons_message(daemon):
    with rangedik.Client(daemon.prefix) as client:
        with pytest.raises(rangedik.RefusedError, match="no_such_robot"):
            client.open_session("no_such_robot")
        s = client.open_session("ur5")
        s.close()
        s.close()  # again: nothing
        with pytest.raises(rangedik.ClosedError):
            s.solve(START, DOWN)
    with pytest.raises(rangedik.ClosedError):
        client.robots()
    with pytest.raises(rangedik.NotServingError):
        rangedik.Client(unique_prefix())


def test_a_killed_daemon_raises_not_serving():
    d = Daemon(unique_prefix())
    try:
        with rangedik.Client(d.prefix) as client, client.open_session("ur5") as s:
            s.solve(START, DOWN, SPIN_FREE, timeout=1.0)
            os.kill(d.process.pid, signal.SIGKILL)
            d.process.wait()
            start = time.monotonic()
            with pytest.raises(rangedik.NotServingError):
                while time.monotonic() - start < 5:
                    s.solve(START, DOWN, SPIN_FREE, timeout=1.0)
            assert time.monotonic() - start < 1.0
    finally:
        d.stop()


def test_a_session_outlives_its_client_object(daemon):
    client = rangedik.Client(daemon.prefix)
    s = client.open_session("ur5")
    client.close()
    del client
    assert s.solve(START, DOWN, SPIN_FREE, timeout=1.0).status != "rejected"
    s.close()


def test_the_collision_world_changes_live(daemon):
    with rangedik.Client(daemon.prefix) as client, client.open_session("ur5") as s:
        assert math.isnan(s.solve(START, DOWN, SPIN_FREE, timeout=1.0).world_distance)
        client.add_obstacle("ball", "sphere", [START[0], START[1], START[2] + 0.3], radius=0.05)
        answer = s.solve(START, DOWN, SPIN_FREE, timeout=1.0)
        assert 0.05 < answer.world_distance < 0.3 and not answer.too_close
        with pytest.raises(rangedik.RefusedError, match="ball"):
            client.add_obstacle("ball", "sphere", [0, 0, 0], radius=0.05)
        with pytest.raises(ValueError, match="radius"):
            client.add_obstacle("pipe", "capsule", [0, 0, 0], half_length=0.1)
        with pytest.raises(ValueError, match="shape"):
            client.add_obstacle("cone", "cone", [0, 0, 0])
        with pytest.raises(rangedik.RefusedError, match="no such obstacle"):
            client.remove_obstacle("nope")
        client.add_obstacle("shelf", "box", [1.0, 1.0, 1.0], [0, 0, 0, 1], half_extents=[0.1, 0.2, 0.05])
        client.add_obstacle("floor", "halfspace", [0.0, 0.0, -0.5])
        client.move_obstacle("floor", [0.0, 0.0, -0.2])
        client.set_min_distance(1.0)
        assert s.solve(START, DOWN, SPIN_FREE, timeout=1.0).too_close
        client.clear_world()
        client.set_min_distance(0.02)
        answer = s.solve(START, DOWN, SPIN_FREE, timeout=1.0)
        assert math.isnan(answer.world_distance) and not answer.too_close


# A UR5 configuration with its wrist inside its shoulder (self-collision distance -35 mm).
IN_COLLISION = [0.4913553, -3.6558834, 2.7541482, -0.6342941, -1.2469375, 0.0]


def test_distance_limits_reset_too_close_and_self_distance(session):
    answer = session.solve(START, DOWN, tolerances=SPIN_FREE, timeout=1.0)
    assert answer.self_distance >= 0.02 and not answer.too_close and not answer.distance_limited
    # A reset into collision is refused with the daemon's reason; asked for, it is taken, and
    # the answers from there are flagged and never closer until the pair is clear.
    with pytest.raises(rangedik.RefusedError, match="too close"):
        session.reset(IN_COLLISION)
    session.reset(IN_COLLISION, too_close=True)
    session.configure(budget_us=200_000)
    goal = [-0.1, 0.1, 0.1]
    distances = []
    for _ in range(50):
        answer = session.solve(goal, DOWN, tolerances=[0, 0, 0] + [math.inf] * 3, timeout=2.0)
        distances.append(answer.self_distance)
        assert answer.too_close == (answer.self_distance < 0.02)
    assert distances[0] < 0.0
    assert all(b >= a - 1e-9 or a >= 0.02 for a, b in zip(distances, distances[1:]))
