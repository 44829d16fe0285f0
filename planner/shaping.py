"""Input shaping of toppra plans (issue 21 item 3): ZV, ZVD and EI shapers at the hanging load's pendulum
frequency, applied on the path.

**The shapers** (N C Singer and W P Seering, "Preshaping command inputs to reduce system vibration", J. Dyn.
Sys. Meas. Control 112, 1990; W Singhose, W Seering and N Singer, "Residual vibration reduction using vector
diagrams to generate shaping inputs", J. Mech. Design 116, 1994). A shaper is a train of impulses (t_i, A_i),
sum A_i = 1, t_1 = 0; a command convolved with it leaves the residual vibration of a linear oscillator of
natural frequency omega and damping ratio zeta at the fraction

    V(omega, zeta) = exp(-zeta omega t_n) sqrt(C^2 + S^2),
    C = sum_i A_i exp(zeta omega t_i) cos(omega_d t_i),  S = sum_i A_i exp(zeta omega t_i) sin(omega_d t_i),

omega_d = omega sqrt(1 - zeta^2), of what the unshaped command given at t_n leaves (the sensitivity curve,
`residual`).
With K = exp(-zeta pi / sqrt(1 - zeta^2)) and T_d = 2 pi / omega_d the damped period:

- ZV: A = (1, K) / (1 + K) at t = (0, T_d / 2): V = 0 at the design frequency; costs T_d / 2.
- ZVD: A = (1, 2 K, K^2) / (1 + K)^2 at t = (0, T_d / 2, T_d): V = 0 and dV/domega = 0 there; costs T_d.
- EI (extra-insensitive, tolerance V_tol, e.g. 5 %): three impulses whose V is V_tol at the design frequency, a
  local maximum there, and zero at one frequency below and one above it; undamped the closed form
  A = ((1 + V_tol) / 4, (1 - V_tol) / 2, (1 + V_tol) / 4) at t = (0, T / 2, T). With damping those conditions
  (six equations in A_1, A_3, t_2, t_3 and the two zeros) are solved by Newton's method from the undamped
  form (`scipy.optimize.fsolve`) rather than taken from a published curve fit. Costs about T_d.

ZV tolerates little frequency error (undamped V = |cos(pi / 2 x)|, x the actual over the design frequency:
16 % at 10 % error, 31 % at 20 %); ZVD more (cos^2(pi / 2 x): 2.4 % at 10 %, 9.5 % at 20 %), EI with V_tol 5 %
stays within about 5 % over +- 20 %. The frequency error a designer states (`shaping_frequency_error` in the lift
file) does not choose the shaper: the shaper's V at that error is reported beside it (plan.json `shaping`).

**The design frequency.** The pendulum's small-angle modes (`models.hanging.small_angle_periods`, the pins
linearised about hanging still, crane at rest, base level) at `POSES_PER_SEGMENT` poses along each segment of
the path; the shaper of a segment is designed at the longest of those periods (the pendulum's first mode). Why
the longest and not a mean: a suspension on two perpendicular pins has one mode per pin, the swing about pin 1
(the boom's plane: what a lift of boom, column and telescopes excites, with no slew) and the shorter one about
pin 2 (across it, what a slew excites); the lift's own motion excites the first, and the second is reported
with the shaper's V at its frequency. Their periods hardly change along a path (the pivot's geometry relative
to gravity is the same at every pose: 2.161 s and 2.040 s on urdf/hanging_crane.toml at every pose of the
default lift), so a mean over the path would differ from the longest by nothing. The damping ratio of that
mode comes from the pins' viscous damping (`models.hanging.small_angle_modes`: the hybrid dynamics linearised
about hanging still, its eigenvalues lambda = -zeta omega +- i omega_d).

**On the path.** A toppra plan is s(t) along a segment's path q(s) (rest to rest, s from 0 to 1). The shaped
plan convolves the path parameter, s~(t) = sum_i A_i s(t - t_i), and follows the same path: q = q(s~),
q' = q_s s~', q'' = q_ss s~'^2 + q_s s~'' (the path's spline derivatives, toppra's `SplineInterpolator`). The
load's pivot therefore stays on the planned path; what that leaves un-cancelled: the shaper cancels a linear
oscillator driven by a linear function of the command, and the pivot's acceleration is linear in s~'' but
not in s~'^2 (the path's curvature term q_ss s~'^2, the centripetal part of a curved path, is a square of the
convolved speed, not the convolution of the squared speed), and the pendulum itself is linear only at small
angles. On the default lift's straight joint-space segments the tip's path in space is still curved (the
boom's rotation), so some swing remains: the tests measure how much.

Each segment is shaped on its own and the next segment starts when the shaped one has come to rest: the path
has a corner where segments meet (the sections' retraction, then the synchronous lift), and a convolved s~
would pass that corner moving, with a jump of q'. Each segment is longer by the shaper's duration t_n.

**Limits.** The shaped speed s~' and s~'' are weighted means (A_i > 0) of time-shifted ones, so a joint speed
limit holds wherever the path's q_s is the same over the shifted instants (a straight joint-space segment:
exactly); a force limit depends on the state and need not hold, and a flow limit neither (the cylinders'
leverage changes along the path: the default lift's shaped plans take up to 1 % more pump flow than toppra's
bound). The shaped plan is checked (`planner.check`, the swing simulated): the check is its verdict. Where it
exceeds a capacity, `planner.lift.plan_lift_shaped` has toppra plan again at a lower capacity share and shapes
that (at most `planner.lift.SHAPING_REPLANS` times); what is still exceeded is the check's FAIL.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from liftplan.models.crane import Crane
from liftplan.models.errors import LiftplanError
from liftplan.models.hanging import small_angle_modes, small_angle_periods

from .timing import TimedLift

SHAPERS = ("none", "zv", "zvd", "ei")
DEFAULT_FREQUENCY_ERROR = 0.2    # the frequency error a shaper's sensitivity is reported at (+-)
DEFAULT_EI_TOLERANCE = 0.05      # the EI shaper's V_tol
POSES_PER_SEGMENT = 5            # poses per path segment the pendulum's modes are computed at


@dataclass(frozen=True)
class Shaper:
    """A train of impulses (times s, amplitudes, sum 1) designed for the natural frequency `omega` (rad/s) and
    the damping ratio `zeta`; `tolerance` the EI shaper's V_tol (None for ZV and ZVD)."""

    kind: str
    omega: float
    zeta: float
    times: np.ndarray
    amplitudes: np.ndarray
    tolerance: float | None = None

    @property
    def duration(self) -> float:
        """t_n: what the shaper adds to a rest-to-rest motion (s)."""
        return float(self.times[-1])

    def residual(self, omega, zeta: float | None = None):
        """V: the residual vibration this shaper leaves an oscillator of natural frequency `omega` (rad/s;
        array or scalar) and damping ratio `zeta` (None: its own), as a fraction of the unshaped command's
        (module docstring)."""
        return residual_vibration(self.times, self.amplitudes, omega, self.zeta if zeta is None else zeta)

    def to_dict(self) -> dict:
        return {"type": self.kind, "frequency_rad_s": float(self.omega), "period_s": 2 * math.pi / float(self.omega),
                "damping_ratio": float(self.zeta), "impulse_times_s": [float(x) for x in self.times],
                "impulse_amplitudes": [float(x) for x in self.amplitudes], "duration_s": self.duration,
                **({"tolerance": float(self.tolerance)} if self.tolerance is not None else {})}


def residual_vibration(times, amplitudes, omega, zeta: float):
    """V(omega, zeta) of impulses (times, amplitudes) (Singer & Seering 1990; module docstring)."""
    t = np.asarray(times, float)
    A = np.asarray(amplitudes, float)
    w = np.asarray(omega, float)[..., None]
    wd = w * math.sqrt(1.0 - zeta * zeta)
    decay = np.exp(zeta * w * (t - t[-1]))        # exp(-zeta w t_n) exp(zeta w t_i), without overflow
    C = np.sum(A * decay * np.cos(wd * t), axis=-1)
    S = np.sum(A * decay * np.sin(wd * t), axis=-1)
    return np.sqrt(C * C + S * S)


def _damped(omega: float, zeta: float) -> tuple[float, float]:
    """(K, T_d): K = exp(-zeta pi / sqrt(1 - zeta^2)), T_d = 2 pi / (omega sqrt(1 - zeta^2))."""
    root = math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * math.pi / root), 2 * math.pi / (omega * root)


def zv(omega: float, zeta: float = 0.0) -> Shaper:
    K, Td = _damped(omega, zeta)
    return Shaper("zv", omega, zeta, np.array([0.0, Td / 2]), np.array([1.0, K]) / (1 + K))


def zvd(omega: float, zeta: float = 0.0) -> Shaper:
    K, Td = _damped(omega, zeta)
    return Shaper("zvd", omega, zeta, np.array([0.0, Td / 2, Td]), np.array([1.0, 2 * K, K * K]) / (1 + K) ** 2)


def ei(omega: float, zeta: float = 0.0, tolerance: float = DEFAULT_EI_TOLERANCE) -> Shaper:
    """The extra-insensitive shaper (module docstring): V = tolerance at omega with dV/domega = 0, V = 0 at one
    frequency below and one above."""
    V = float(tolerance)
    if not 0.0 < V < 1.0:
        raise ValueError(f"EI tolerance {V}: must lie in (0, 1)")
    T = 2 * math.pi / omega
    A0 = np.array([(1 + V) / 4, (1 - V) / 2, (1 + V) / 4])
    t0 = np.array([0.0, T / 2, T])
    if zeta == 0.0:
        return Shaper("ei", omega, 0.0, t0, A0, V)
    # the undamped zeros: cos(w T / 2) = -(1 - V) / (1 + V)
    x = math.acos(-(1 - V) / (1 + V)) / math.pi
    guess = np.array([A0[0], A0[2], t0[1], t0[2], x * omega, (2 - x) * omega])
    root = math.sqrt(1 - zeta * zeta)

    def parts(A, t, w):
        decay = np.exp(zeta * w * (t - t[-1]))
        return np.sum(A * decay * np.cos(w * root * t)), np.sum(A * decay * np.sin(w * root * t))

    def equations(z):
        a1, a3, t2, t3, w_lo, w_hi = z
        A, t = np.array([a1, 1 - a1 - a3, a3]), np.array([0.0, t2, t3])
        h = 1e-6 * omega
        dV = (residual_vibration(t, A, omega + h, zeta) - residual_vibration(t, A, omega - h, zeta)) / (2 * h)
        return [residual_vibration(t, A, omega, zeta) - V, dV / T, *parts(A, t, w_lo), *parts(A, t, w_hi)]

    z, info, ok, message = fsolve(equations, guess, full_output=True, xtol=1e-13)
    a1, a3, t2, t3 = z[:4]
    A = np.array([a1, 1 - a1 - a3, a3])
    if ok != 1 or np.any(A <= 0) or not 0 < t2 < t3 or np.max(np.abs(equations(z))) > 1e-9:
        raise LiftplanError(f"no EI shaper for damping ratio {zeta:.3g} and tolerance {V:g} ({message})",
                            key="shaping_tolerance", valid="a smaller damping ratio or another tolerance")
    return Shaper("ei", omega, zeta, np.array([0.0, t2, t3]), A, V)


def design(kind: str, omega: float, zeta: float = 0.0, tolerance: float = DEFAULT_EI_TOLERANCE) -> Shaper:
    """The shaper `kind` ("zv", "zvd", "ei") for natural frequency omega (rad/s) and damping ratio zeta."""
    if not (math.isfinite(omega) and omega > 0) or not 0.0 <= zeta < 1.0:
        raise ValueError(f"omega {omega}, zeta {zeta}: need omega > 0 and 0 <= zeta < 1")
    if kind == "zv":
        return zv(omega, zeta)
    if kind == "zvd":
        return zvd(omega, zeta)
    if kind == "ei":
        return ei(omega, zeta, tolerance)
    raise ValueError(f"unknown shaper {kind!r}; valid: zv, zvd, ei")


@dataclass(frozen=True)
class ShapingDesign:
    """What the shaper of one segment is designed at: the poses' longest small-angle period and every mode."""

    shaper: Shaper
    periods: np.ndarray         # (poses, p) small-angle periods (s) at the segment's poses
    zeta: np.ndarray            # (p,) each mode's damping ratio at the segment's middle pose


def design_for_segment(crane: Crane, segment, kind: str, tolerance: float = DEFAULT_EI_TOLERANCE,
                       frequency_scale: float = 1.0, data=None) -> ShapingDesign:
    """The shaper of one path segment (`planner.path.PathSegment`): designed at the longest small-angle period
    over its poses (module docstring) times 1 / `frequency_scale` in frequency (the frequency the designer
    assumes: 1 the model's; a test of robustness designs at another), the damping ratio of that mode."""
    poses = [segment(s) for s in np.linspace(0.0, 1.0, POSES_PER_SEGMENT)]
    periods = np.array([small_angle_periods(crane, q, None, data) for q in poses])
    omega_modes, zeta = small_angle_modes(crane, poses[POSES_PER_SEGMENT // 2], None, data)
    longest = float(np.max(periods))
    omega = 2 * math.pi / longest * frequency_scale
    return ShapingDesign(design(kind, omega, float(zeta[0]), tolerance), periods, zeta)


def _profile(traj, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, s', s'') of a toppra constant-acceleration parameterisation at local times u: at rest at s = 0 before
    it starts and at s = 1 after it ends."""
    ts, ss, vel, us = traj._ts, traj._ss, traj._velocities, traj._us
    s, sd, sdd = np.zeros_like(u), np.zeros_like(u), np.zeros_like(u)
    after = u >= ts[-1]
    s[after] = ss[-1]
    inside = (u >= ts[0]) & ~after
    ui = u[inside]
    idx = np.clip(np.searchsorted(ts, ui, side="right") - 1, 0, len(us) - 1)
    dt = ui - ts[idx]
    s[inside] = np.clip(ss[idx] + vel[idx] * dt + 0.5 * us[idx] * dt * dt, ss[0], ss[-1])
    sd[inside] = np.maximum(vel[idx] + us[idx] * dt, 0.0)
    sdd[inside] = us[idx]
    return s, sd, sdd


@dataclass(frozen=True)
class ShapedLift:
    """A toppra plan with each segment's path parameter convolved with its shaper (module docstring): the
    motion at any times (`sample`), its breakpoints (`t`: where the acceleration may jump) and segments."""

    timed: TimedLift
    designs: tuple[ShapingDesign, ...]
    starts: tuple[float, ...]          # each segment's start time in the shaped plan

    feasible = True
    message = ""

    @property
    def segment_times(self) -> list:
        return [(t0, t0 + traj.duration + d.shaper.duration, name)
                for t0, traj, d, (_, _, name) in zip(self.starts, self.timed.trajectories, self.designs,
                                                     self.timed.segment_times)]

    @property
    def duration(self) -> float:
        return self.segment_times[-1][1]

    @property
    def t(self) -> np.ndarray:
        """The breakpoints: every gridpoint time of every shifted copy, and the segments' ends."""
        points = [np.array([0.0, self.duration])]
        for t0, traj, d in zip(self.starts, self.timed.trajectories, self.designs):
            points.append((t0 + d.shaper.times[:, None] + np.asarray(traj._ts)[None, :]).ravel())
        b = np.sort(np.concatenate(points))
        keep = np.r_[True, np.diff(b) > 1e-9]
        b = b[keep]
        b[-1] = self.duration
        return b

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, v, a at any times of the shaped plan (exact: the toppra profile's shifted copies on the path)."""
        times = np.atleast_1d(np.asarray(times, float))
        n = self.timed.crane.nq
        q, v, a = (np.zeros((len(times), n)) for _ in range(3))
        ends = self.segment_times
        for k, (segment, traj, d) in enumerate(zip(self.timed.path.segments, self.timed.trajectories, self.designs)):
            t0, t1, _ = ends[k]
            last = k == len(ends) - 1
            inside = (times >= t0 - 1e-12) & ((times <= t1 + 1e-12) if last else (times < t1))
            if k == 0:
                inside |= times < t0
            if last:
                inside |= times > t1
            local = times[inside] - t0
            s, sd, sdd = (np.zeros_like(local) for _ in range(3))
            for tau, A in zip(d.shaper.times, d.shaper.amplitudes):
                si, sdi, sddi = _profile(traj, local - tau)
                s, sd, sdd = s + A * si, sd + A * sdi, sdd + A * sddi
            s = np.clip(s, 0.0, 1.0)
            qs, qss = segment(s, 1), segment(s, 2)
            q[inside] = segment(s)
            v[inside] = qs * sd[:, None]
            a[inside] = qss * (sd * sd)[:, None] + qs * sdd[:, None]
        return q, v, a


def shape(crane: Crane, timed: TimedLift, kind: str, tolerance: float = DEFAULT_EI_TOLERANCE,
          frequency_scale: float = 1.0, data=None) -> ShapedLift:
    """The toppra plan `timed` shaped (module docstring); `crane` the hanging crane the pendulum is of."""
    if crane.hanging is None:
        raise LiftplanError(f"crane '{crane.name}' holds its load rigidly: there is no pendulum to shape for",
                            file=crane.source, key="shaping",
                            valid='"none" for a rigid-load crane (shaping needs [tip] hanging = true)')
    if not timed.feasible:
        raise ValueError("an infeasible plan cannot be shaped")
    designs, starts, t = [], [], 0.0
    for segment, traj in zip(timed.path.segments, timed.trajectories):
        d = design_for_segment(crane, segment, kind, tolerance, frequency_scale, data)
        designs.append(d)
        starts.append(t)
        t += traj.duration + d.shaper.duration
    return ShapedLift(timed, tuple(designs), tuple(starts))


def shaping_block(shaped: ShapedLift, frequency_error: float, unshaped_duration: float) -> dict:
    """plan.json's `shaping` (docs/formats.md): the shaper of each segment, the modes it was designed from, its
    residual vibration V at the designer's +- frequency error and at every mode's frequency."""
    segments = []
    for (t0, t1, name), d in zip(shaped.segment_times, shaped.designs):
        s = d.shaper
        modes = 2 * math.pi / np.max(d.periods, axis=0)
        segments.append({"name": name, "t_start_s": float(t0), "t_end_s": float(t1), "shaper": s.to_dict(),
                         "modes": [{"period_s": float(2 * math.pi / w), "damping_ratio": float(z),
                                    "residual_fraction": float(s.residual(w, float(z)))}
                                   for w, z in zip(modes, d.zeta)],
                         "residual_fraction_at_error": {
                             f"{-frequency_error:+g}": float(s.residual(s.omega * (1 - frequency_error))),
                             f"{frequency_error:+g}": float(s.residual(s.omega * (1 + frequency_error)))}})
    kind = shaped.designs[0].shaper.kind
    return {"type": kind, "on": "the path parameter s(t) of each segment (planner.shaping)",
            "designed_at": "the longest small-angle period of the pendulum over each segment's poses "
                           "(models.hanging.small_angle_periods), the damping ratio of that mode",
            "frequency_error": float(frequency_error), "toppra_duration_s": float(unshaped_duration),
            "added_s": float(shaped.duration - unshaped_duration), "segments": segments}
