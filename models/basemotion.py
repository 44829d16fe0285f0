"""Motion of the crane base (the pedestal frame) over time: the currency between
`models.seakeeping` (which produces it) and `models.dynamics` (which imposes it).

Frames and conventions (docs/design.md):

* earth frame E: inertial, z up, gravity (0, 0, -g);
* base frame B: the crane's root frame (the URDF's root link, fixed to the deck
  at the pedestal), whose motion is the vessel's motion at that point.

A base state holds, in Pinocchio's LOCAL convention (the same as the velocity
and acceleration of a free-flyer joint):

* ``position`` p (3,): origin of B in E, m;
* ``rotation`` R (3, 3): axes of B in E (x_E = R x_B + p);
* ``velocity`` (6,): spatial velocity [v, w] of B expressed in B:
  v = R^T dp/dt, w = R^T w_E (m/s, rad/s);
* ``acceleration`` (6,): the time derivative of ``velocity``:
  [R^T d2p/dt2 - w x v, dw/dt] (m/s^2, rad/s^2). The classical acceleration
  of the base origin expressed in B is acceleration[:3] + w x v.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from .constants import STANDARD_GRAVITY
from .errors import LiftplanError
from .files import number_array

__all__ = ["STANDARD_GRAVITY", "BaseState", "FIXED_BASE", "BaseMotion"]


@dataclass(frozen=True)
class BaseState:
    """The crane base at one instant (see the module docstring for the conventions)."""

    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(6))
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def gravity_in_base(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Gravity acceleration (3,) expressed in the base frame: R^T (0, 0, -g) = -g (R_20, R_21, R_22)."""
        return -g * np.asarray(self.rotation, float)[2]


FIXED_BASE = BaseState()


class BaseMotion:
    """Sampled time history of the crane base, evaluated at any time by interpolation.

    Arrays: ``t`` (M,), ``position`` (M, 3), ``rotation`` (M, 3, 3),
    ``velocity`` (M, 6), ``acceleration`` (M, 6), conventions as in the module
    docstring. Vectors are interpolated linearly, rotations by slerp; outside
    [t[0], t[-1]] the motion is not defined and `at` raises.
    """

    def __init__(self, t, position, rotation, velocity, acceleration, *, source: str = "base motion"):
        t = np.asarray(t, dtype=float)
        position = np.asarray(position, dtype=float)
        rotation = np.asarray(rotation, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        acceleration = np.asarray(acceleration, dtype=float)
        m = t.shape[0] if t.ndim == 1 else -1
        expected = {"t": (t, (m,)), "position": (position, (m, 3)), "rotation": (rotation, (m, 3, 3)),
                    "velocity": (velocity, (m, 6)), "acceleration": (acceleration, (m, 6))}
        for key, (arr, shape) in expected.items():
            if m < 1 or arr.shape != shape:
                raise LiftplanError(f"shape {arr.shape}, expected {shape}", file=source, key=key)
            if not np.all(np.isfinite(arr)):
                raise LiftplanError("contains NaN or infinite values", file=source, key=key)
        if m > 1 and np.any(np.diff(t) < 0):
            i = int(np.argmax(np.diff(t) < 0))
            raise LiftplanError(f"times must not decrease; t[{i + 1}] = {t[i + 1]} after t[{i}] = {t[i]}",
                                file=source, key="t")
        # a time may repeat (a plan stores both sides of an acceleration jump); the rotation is one there
        distinct = np.r_[True, np.diff(t) > 0]
        self.t, self.position, self.rotation = t, position, rotation
        self.velocity, self.acceleration = velocity, acceleration
        self.source = source
        self._slerp = Slerp(t[distinct], Rotation.from_matrix(rotation[distinct])) if distinct.sum() > 1 else None

    @classmethod
    def constant(cls, state: BaseState = FIXED_BASE) -> "BaseMotion":
        """A base held in one state at all times (for example a tilted, accelerating deck).

        A single-sample motion is defined at every time."""
        return cls([0.0], [state.position], [state.rotation], [state.velocity], [state.acceleration])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def _check_times(self, times: np.ndarray) -> None:
        if self._slerp is None:
            return
        tol = 1e-9 * max(1.0, abs(self.t[-1]))
        if np.any(times < self.t[0] - tol) or np.any(times > self.t[-1] + tol):
            raise LiftplanError(f"times {times.min():.3f}..{times.max():.3f} s lie outside the record "
                                f"{self.t[0]:.3f}..{self.t[-1]:.3f} s", file=self.source, key="t")

    def sample(self, times) -> "BaseMotion":
        """The motion at the given times, as a new sampled `BaseMotion`."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        self._check_times(times)
        if self._slerp is None:
            idx = np.zeros(len(times), dtype=int)
            return BaseMotion(times, self.position[idx], self.rotation[idx], self.velocity[idx],
                              self.acceleration[idx], source=self.source)
        tc = np.clip(times, self.t[0], self.t[-1])

        def lerp(arr):
            return np.stack([np.interp(tc, self.t, arr[:, j]) for j in range(arr.shape[1])], axis=1)

        return BaseMotion(times, lerp(self.position), self._slerp(tc).as_matrix(), lerp(self.velocity),
                          lerp(self.acceleration), source=self.source)

    def at(self, t: float) -> BaseState:
        """The base state at time t (s)."""
        s = self.sample([t])
        return BaseState(rotation=s.rotation[0], velocity=s.velocity[0], acceleration=s.acceleration[0],
                         position=s.position[0])

    def gravity_in_base(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Gravity (M, 3) in the base frame at each sample: R^T (0, 0, -g), the third rows of R times -g."""
        return -g * np.asarray(self.rotation, float)[:, 2, :]

    def specific_force(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Specific force (M, 3) at the base origin in base axes, what an accelerometer there reads:
        f = R^T (d2p/dt2 - (0, 0, -g)) = acceleration[:3] + w x v - R^T (0, 0, -g); (0, 0, g) at rest."""
        v, w = self.velocity[:, :3], self.velocity[:, 3:]
        return self.acceleration[:, :3] + np.cross(w, v) - self.gravity_in_base(g)

    def to_dict(self) -> dict:
        """The `base_motion` block of plan.json (SI units, quaternions as x, y, z, w)."""
        return {"t": self.t.tolist(), "position": self.position.tolist(),
                "quaternion_xyzw": Rotation.from_matrix(self.rotation).as_quat().tolist(),
                "velocity": self.velocity.tolist(), "acceleration": self.acceleration.tolist(),
                "convention": "pinocchio LOCAL: velocity [v, w] of the base in base axes; acceleration its time derivative"}

    @classmethod
    def from_dict(cls, data: dict, source: str = "base_motion") -> "BaseMotion":
        """The base motion of a plan.json block (`to_dict`); every key checked for type, shape and finiteness,
        each quaternion for unit norm (1e-6, then normalised), before anything is built from it."""
        keys = ("t", "position", "quaternion_xyzw", "velocity", "acceleration")
        if not isinstance(data, dict):
            raise LiftplanError("must be an object", file=source, valid=", ".join(keys))
        arrays = {}
        for key in keys:
            if key not in data:
                raise LiftplanError("missing key", file=source, key=key, valid=", ".join(keys))
            arrays[key] = number_array(data[key], source, key)
        m = arrays["t"].shape[0] if arrays["t"].ndim == 1 else -1
        shapes = {"t": (m,), "position": (m, 3), "quaternion_xyzw": (m, 4), "velocity": (m, 6),
                  "acceleration": (m, 6)}
        for key, shape in shapes.items():
            if m < 1 or arrays[key].shape != shape:
                raise LiftplanError(f"shape {list(arrays[key].shape)}, expected {list(shape)}", file=source, key=key)
        with np.errstate(over="ignore"):
            norms = np.linalg.norm(arrays["quaternion_xyzw"], axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-6):
            i = int(np.argmax(np.abs(norms - 1.0)))
            raise LiftplanError(f"quaternion {i} has norm {norms[i]:.6g}", file=source, key="quaternion_xyzw",
                                valid="unit quaternions x, y, z, w")
        rotation = Rotation.from_quat(arrays["quaternion_xyzw"] / norms[:, None]).as_matrix()
        return cls(arrays["t"], arrays["position"], rotation, arrays["velocity"], arrays["acceleration"],
                   source=source)
