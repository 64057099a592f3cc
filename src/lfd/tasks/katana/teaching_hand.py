"""A simulated teacher's hand that back-drives an arm whose motors are off (kinesthetic teaching).

The hand is a Cartesian spring-damper between an intended, human-like tool path and the tool site,
applied as an external wrench at the tool (``mj_applyFT`` into ``qfrc_applied``). The arm is not
position-controlled while the hand pulls: its servos produce no torque (see :func:`motors_off`), only
joint damping, friction and the model's gravity compensation act. The recorded motion is therefore
what the arm's own dynamics make of the hand's pull, not a copy of the path.

The intended path (:class:`HandPath`) is a cubic Bezier curve from the start to the target traversed
with a minimum-jerk time law (zero velocity and acceleration at both ends); its two inner control
points are the randomised via points (pick: a point above the target, so the final approach is
vertical; place: lifted points above start and target, a lifting arc). Hand tremor is band-limited
noise (a sum of sinusoids between 6 and 12 Hz, the physiological tremor band, random phases) added to
the hand position.

All positions and forces are in the **world frame** [m], [N], [N m]; times in [s].
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.control.motion import min_jerk
from lfd.errors import InvalidInputError
from lfd.robots.arm import Arm
from lfd.validation import check_array


@dataclass(frozen=True)
class HandPath:
    """The teacher's intended tool path: a cubic Bezier (4 control points, world frame [m]) traversed
    in ``duration_s`` [s] with a minimum-jerk time law; the hand stays at the end point afterwards."""

    control_points: np.ndarray
    duration_s: float

    def position(self, t: float) -> np.ndarray:
        """Hand position (3,) [m, world] at time ``t`` [s] since the start of the demonstration."""
        u = float(min_jerk(np.array(t / self.duration_s)))
        p0, p1, p2, p3 = self.control_points
        w = 1.0 - u
        return w**3 * p0 + 3 * w**2 * u * p1 + 3 * w * u**2 * p2 + u**3 * p3

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """Hand positions (n, 3) at times ``t`` (n,) [s]."""
        return np.stack([self.position(float(ti)) for ti in np.atleast_1d(t)])

    @property
    def start(self) -> np.ndarray:
        return self.control_points[0].copy()

    @property
    def end(self) -> np.ndarray:
        return self.control_points[3].copy()


def make_hand_path(start: npt.ArrayLike, target: npt.ArrayLike, task: str, rng: np.random.Generator,
                   *, mean_speed: tuple[float, float] = (0.06, 0.10), min_duration: float = 1.5,
                   max_duration: float = 5.0, up: npt.ArrayLike = (0.0, 0.0, 1.0)) -> HandPath:
    """A randomised, human-like path from ``start`` to ``target`` (3,) [m, world] for ``task``.

    - ``pick``: first via point part-way toward the target and displaced sideways at random; second
      via point 4-8 cm straight above the target (vertical final approach, "from above").
    - ``place``: both via points lifted 5-9 cm (random) above the start and the target: a lifting arc.

    The duration follows from the path length and a mean speed drawn from ``mean_speed`` [m/s].
    """
    p0 = check_array(start, "start", (3,))
    pg = check_array(target, "target", (3,))
    up_v = check_array(up, "up", (3,))
    d = pg - p0
    if task == "pick":
        side = rng.normal(0.0, 0.02, 3)
        side -= up_v * (side @ up_v)
        p1 = p0 + d * rng.uniform(0.25, 0.45) + side + up_v * rng.uniform(0.0, 0.03)
        p2 = pg + up_v * rng.uniform(0.04, 0.08) + rng.normal(0.0, 0.005, 3)
    elif task == "place":
        lift = rng.uniform(0.05, 0.09)
        p1 = p0 + up_v * lift + d * rng.uniform(0.0, 0.2) + rng.normal(0.0, 0.005, 3)
        p2 = pg + up_v * rng.uniform(0.05, 0.09) - d * rng.uniform(0.0, 0.2) + rng.normal(0.0, 0.005, 3)
    else:
        raise InvalidInputError(f"unknown task '{task}'. Available tasks: ['pick', 'place']")
    ctrl = np.stack([p0, p1, p2, pg])
    # Bezier length (dense polyline) and a human mean speed give the duration.
    probe = HandPath(ctrl, 1.0).sample(np.linspace(0.0, 1.0, 101))
    length = float(np.linalg.norm(np.diff(probe, axis=0), axis=1).sum())
    duration = float(np.clip(length / rng.uniform(*mean_speed), min_duration, max_duration))
    return HandPath(ctrl, duration)


@dataclass(frozen=True)
class Tremor:
    """Band-limited hand tremor: a sum of ``n`` sinusoids per axis with frequencies in ``band_hz``,
    random phases, scaled to an RMS amplitude ``rms_m`` [m] per axis; faded in over ``fade_s`` [s]."""

    freqs_hz: np.ndarray  # (n, 3)
    phases: np.ndarray  # (n, 3)
    amplitude_m: float
    fade_s: float = 0.3

    @classmethod
    def random(cls, rng: np.random.Generator, rms_m: float = 0.0008, band_hz: tuple[float, float] = (6.0, 12.0),
               n: int = 5, fade_s: float = 0.3) -> Tremor:
        freqs = rng.uniform(band_hz[0], band_hz[1], (n, 3))
        phases = rng.uniform(0.0, 2 * np.pi, (n, 3))
        # each sinusoid has RMS 1/sqrt(2): n of them with amplitude a give RMS a*sqrt(n/2)
        amp = rms_m / np.sqrt(n / 2.0) if n > 0 else 0.0
        return cls(freqs, phases, float(amp), fade_s)

    def offset(self, t: float) -> np.ndarray:
        """Tremor displacement (3,) [m] at time ``t`` [s]."""
        fade = min(1.0, t / self.fade_s) if self.fade_s > 0 else 1.0
        return fade * self.amplitude_m * np.sin(2 * np.pi * self.freqs_hz * t + self.phases).sum(axis=0)


@dataclass(frozen=True)
class HandGains:
    """Impedance of the teacher's grip on the tool.

    Attributes:
        stiffness: translational spring [N/m].
        damping: translational damper on the tool's velocity [N s/m].
        rot_stiffness: wrist spring turning the approach axis (+x) toward ``down`` [N m/rad]; 0 = none.
        rot_damping: damper on the tool's angular velocity [N m s/rad].
        max_force: the hand's force is clipped to this norm [N] (a person does not pull harder).
    """

    stiffness: float = 300.0
    damping: float = 25.0
    rot_stiffness: float = 0.8
    rot_damping: float = 0.04
    max_force: float = 30.0


@contextmanager
def motors_off(arm: Arm) -> Iterator[None]:
    """Switch the arm's position servos off: their gain and bias are zeroed, so they exert no torque
    (joint damping, friction and gravity compensation, defined in the MJCF, still act; the gripper
    servo stays on). On exit the servos are switched back on holding the current joint angles, as the
    Katana's ``motor on`` does."""
    m = arm.cell.model
    idx = arm.act_idx
    gain = m.actuator_gainprm[idx].copy()
    bias = m.actuator_biasprm[idx].copy()
    try:
        m.actuator_gainprm[idx] = 0.0
        m.actuator_biasprm[idx] = 0.0
        yield
    finally:
        m.actuator_gainprm[idx] = gain
        m.actuator_biasprm[idx] = bias
        arm.cell.data.ctrl[idx] = np.clip(arm.q, arm.lower, arm.upper)
        arm.cell.data.qfrc_applied[:] = 0.0


class TeacherHand:
    """Applies the hand's wrench at the arm's tool site at every physics step.

    Args:
        arm: the arm being taught (its motors should be off, see :func:`motors_off`).
        path: intended tool path (world frame).
        tremor: hand tremor added to the path (or None).
        gains: impedance of the grip.
        down: direction the wrist spring turns the approach axis to (world, default -z); None = no
            wrist spring.
    """

    def __init__(self, arm: Arm, path: HandPath, tremor: Tremor | None, gains: HandGains,
                 down: npt.ArrayLike | None = (0.0, 0.0, -1.0)) -> None:
        self.arm, self.path, self.tremor, self.gains = arm, path, tremor, gains
        self.down = None if down is None else np.asarray(down, dtype=float) / np.linalg.norm(down)
        self.site = arm.tool_site_id
        self.body = int(arm.cell.model.site_bodyid[self.site])
        self._vel = np.zeros(6)

    def hand_position(self, t: float) -> np.ndarray:
        """Where the hand is at ``t`` [s]: the intended path plus tremor (world frame [m])."""
        p = self.path.position(t)
        return p + self.tremor.offset(t) if self.tremor is not None else p

    def step(self, t: float) -> np.ndarray:
        """Advance the physics by one timestep with the hand's wrench computed from the current state;
        ``t`` [s] is the time since the demonstration started. Returns the applied force (3,) [N]."""
        m, d = self.arm.cell.model, self.arm.cell.data
        mujoco.mj_step1(m, d)
        pos = d.site_xpos[self.site]
        rot = d.site_xmat[self.site].reshape(3, 3)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self.site, self._vel, 0)
        ang, lin = self._vel[:3], self._vel[3:]
        g = self.gains
        force = g.stiffness * (self.hand_position(t) - pos) - g.damping * lin
        norm = float(np.linalg.norm(force))
        if norm > g.max_force:
            force *= g.max_force / norm
        torque = -g.rot_damping * ang
        if self.down is not None and g.rot_stiffness > 0:
            axis = rot[:, 0]
            c = np.cross(axis, self.down)
            s = float(np.linalg.norm(c))
            if s > 1e-12:
                angle = float(np.arctan2(s, axis @ self.down))
                torque = torque + g.rot_stiffness * angle * c / s
        d.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(m, d, force, torque, pos.copy(), self.body, d.qfrc_applied)
        mujoco.mj_step2(m, d)
        return force


__all__ = ["HandGains", "HandPath", "TeacherHand", "Tremor", "make_hand_path", "motors_off"]
