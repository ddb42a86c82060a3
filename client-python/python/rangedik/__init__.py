"""Python client of the rangedik daemon: real-time ranged inverse kinematics over iceoryx2.

    import rangedik
    with rangedik.Client() as client, client.open_session("ur5") as session:
        answer = session.solve([0.49, 0.11, 0.45], [-0.7071068, 0.7071068, 0.0, 0.0],
                               tolerances=[0, 0, 0, 0, 0, float("inf")])
        print(answer.status, answer.joints)

Objects belong to the thread that made them. Errors are exceptions derived from
``rangedik.Error``; bad arguments raise ``ValueError``.
"""

from ._rangedik import (
    TASKS,
    Answer,
    Client,
    ClosedError,
    Error,
    Goal,
    NotServingError,
    RefusedError,
    Session,
    TimeoutError,
)

__all__ = [
    "TASKS",
    "Answer",
    "Client",
    "ClosedError",
    "Error",
    "Goal",
    "NotServingError",
    "RefusedError",
    "Session",
    "TimeoutError",
]
