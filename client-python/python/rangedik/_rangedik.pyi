"""Type stubs of rangedik's native module (src/lib.rs)."""

from types import TracebackType
from typing import Dict, List, Optional, Sequence, Type, Union, final

import numpy as np
import numpy.typing as npt

_Floats = Union[Sequence[float], npt.NDArray[np.float64]]

__all__ = [
    "Answer",
    "Client",
    "ClosedError",
    "Error",
    "Goal",
    "NotServingError",
    "RefusedError",
    "Session",
    "TASKS",
    "TimeoutError",
]

TASKS: List[str]
"""Task names for Session.configure: position, rotation, velocity, acceleration, jerk,
manipulability, self_collision, look_at, joint, world_collision."""

class Error(Exception):
    """A failure talking to the daemon."""

class NotServingError(Error):
    """The daemon is not serving: not running, gone, or the session was closed in it."""

class TimeoutError(Error):
    """No answer within the timeout."""

class RefusedError(Error):
    """The daemon refused the request; nothing changed. The message is the daemon's."""

class ClosedError(Error):
    """The session or client was closed."""

@final
class Answer:
    """The daemon's answer to one goal."""

    @property
    def joints(self) -> npt.NDArray[np.float64]:
        """The joint targets, one per joint; never NaN, always within the limits."""
    @property
    def status(self) -> str:
        """"converged", "iteration_cap", "budget", "rejected", "numerical_failure"."""
    @property
    def solve_time_ns(self) -> int: ...
    @property
    def pose_errors(self) -> npt.NDArray[np.float64]:
        """Per end effector (rows): x, y, z (m), rx, ry, rz (rad) error in the goal frame."""
    @property
    def goals_held(self) -> List[List[bool]]: ...
    @property
    def error(self) -> Optional[str]:
        """Why the goal was rejected (e.g. "non_unit_quaternion"), or None."""
    @property
    def error_detail(self) -> int: ...
    @property
    def sequence(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def loss(self) -> float: ...
    @property
    def deadline_missed(self) -> bool: ...
    @property
    def limited(self) -> List[int]:
        """Joints held at their velocity or acceleration bound this tick."""
    @property
    def paused(self) -> bool: ...
    @property
    def look_at_angle(self) -> float: ...
    @property
    def world_distance(self) -> float:
        """Smallest robot–obstacle distance (m); NaN without obstacles."""
    @property
    def self_distance(self) -> float:
        """Smallest distance of a checked self-collision pair (m); NaN without pairs."""
    @property
    def too_close(self) -> bool:
        """A distance below its limit (world or self); this answer moves it apart."""
    @property
    def distance_limited(self) -> bool:
        """A distance limit changed this answer."""

@final
class Goal:
    """A full goal; setters return the goal so calls chain."""

    timestamp_ns: int
    def __new__(cls) -> "Goal": ...
    def pose(
        self,
        chain: int,
        position: _Floats,
        quaternion: _Floats,
        tolerances: Optional[_Floats] = None,
    ) -> "Goal": ...
    def ranges(
        self,
        chain: int,
        position: _Floats,
        quaternion: _Floats,
        lower: Sequence[float],
        upper: Sequence[float],
        preferred: Optional[Sequence[float]] = None,
    ) -> "Goal": ...
    def free(self, chain: int) -> "Goal": ...
    def joint_range(
        self, joint: int, lower: float, upper: float, preferred: Optional[float] = None
    ) -> "Goal": ...
    def look_at(self, target: Optional[_Floats]) -> "Goal": ...

@final
class Session:
    """An open session on one robot."""

    @property
    def dof(self) -> int: ...
    @property
    def id(self) -> int: ...
    @property
    def robot(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def end_effectors(self) -> List[str]: ...
    @property
    def lower(self) -> npt.NDArray[np.float64]: ...
    @property
    def upper(self) -> npt.NDArray[np.float64]: ...
    @property
    def q0(self) -> npt.NDArray[np.float64]: ...
    @property
    def budget_us(self) -> float: ...
    @property
    def closed(self) -> bool: ...
    def solve(
        self,
        position: _Floats,
        quaternion: _Floats,
        tolerances: Optional[_Floats] = None,
        chain: int = 0,
        timeout: float = 0.01,
    ) -> Answer:
        """Solve a pose goal (quaternion x, y, z, w; tolerances ± per DoF in the goal frame,
        math.inf free; timeout in seconds)."""
    def solve_goal(self, goal: Goal, timeout: float = 0.01) -> Answer: ...
    def send(self, goal: Goal) -> int: ...
    def poll(self) -> Optional[Answer]: ...
    def wait(self, timeout: float = 0.01) -> Answer: ...
    def configure(
        self,
        *,
        weights: Optional[Dict[str, float]] = None,
        losses: Optional[Dict[str, Dict[str, float]]] = None,
        budget_us: Optional[float] = None,
        solver: Optional[str] = None,
        max_iterations: Optional[int] = None,
        nominal_dt: Optional[float] = None,
        max_dt: Optional[float] = None,
        velocity_scale: Optional[float] = None,
        look_at_cone: Optional[float] = None,
        manipulability_goal: Optional[float] = None,
    ) -> None: ...
    def reset(self, q0: Sequence[float], too_close: bool = False) -> None: ...
    def set_wait(self, wait: str) -> None: ...
    def telemetry(self, timeout: float = 0.5) -> Optional[Dict[str, object]]: ...
    def close(self) -> None: ...
    def __enter__(self) -> "Session": ...
    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None: ...

@final
class Client:
    """A connection to the daemon serving under `prefix`."""

    def __new__(cls, prefix: str = "rangedik") -> "Client": ...
    @property
    def prefix(self) -> str: ...
    def robots(self) -> List[str]: ...
    def open_session(self, robot: str, q0: Optional[Sequence[float]] = None) -> Session: ...
    def add_obstacle(
        self,
        id: str,
        shape: str,
        position: _Floats,
        quaternion: Optional[_Floats] = None,
        *,
        radius: Optional[float] = None,
        half_length: Optional[float] = None,
        half_extents: Optional[_Floats] = None,
    ) -> None:
        """Add an obstacle ("sphere", "capsule", "box", "halfspace") to the daemon's world."""
    def move_obstacle(self, id: str, position: _Floats, quaternion: Optional[_Floats] = None) -> None: ...
    def remove_obstacle(self, id: str) -> None: ...
    def clear_world(self) -> None: ...
    def set_min_distance(self, min_distance: float) -> None: ...
    def close(self) -> None: ...
    def __enter__(self) -> "Client": ...
    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None: ...
