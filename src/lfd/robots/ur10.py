"""The UR-10 (CB series) of the push cell: its :class:`ArmSpec`, an independent DH forward kinematics,
the analytic (closed-form) IK and an IK solver seeded by it. The push task's geometry (tool
orientation, push-line reach) is :mod:`lfd.tasks.ur10.push_geometry`.

Frames:

- ``base``: the UR DH frame 0 at the mounting plate, z along the first joint axis (away from the
  mount). In the cell the arm hangs upside down: ``base2world`` = translation to
  :data:`UR10_MOUNT_POSITION` times a rotation of pi about x (see :data:`UR10_MOUNT_ROTATION`).
- ``flange``: DH frame 6 (z out of the tool flange).
- ``tcp``: the tool point :data:`UR10_TCP_OFFSET` past the flange along its z, with the ROS
  ``ee_link`` convention (+x = approach axis = flange z; +y = flange y): site ``ur10_tcp``.

DH parameters, limits and masses are those of the public UR-10 description (docs/reference/robots.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.robots.ik import IKResult, IKSolver
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.sim.transforms import make_transform, rot_x, rot_y
from lfd.validation import check_array

#: Standard DH parameters of the UR-10 CB series [m, rad] (T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)).
UR10_DH_D = np.array([0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922])
UR10_DH_A = np.array([0.0, -0.612, -0.5723, 0.0, 0.0, 0.0])
UR10_DH_ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])

#: Where the base frame sits in the world [m]: 1.43 m above the table top (z = 0), 6 cm off centre in y.
UR10_MOUNT_POSITION = np.array([0.0, 0.06, 1.43])
#: Orientation of the base frame in the world: hung upside down (rotation of pi about world x).
UR10_MOUNT_ROTATION = rot_x(np.pi)
#: Tool point past the flange along the flange z [m] (the study's 16.5 cm end-effector offset).
UR10_TCP_OFFSET = 0.165
#: ``tcp2flange`` rotation: tool +x (approach) = flange +z, tool +y = flange +y.
TCP_IN_FLANGE_ROTATION = rot_y(-np.pi / 2)

UR10_JOINTS = ("ur10_shoulder_pan", "ur10_shoulder_lift", "ur10_elbow", "ur10_wrist_1", "ur10_wrist_2",
               "ur10_wrist_3")
UR10_ACTUATORS = tuple(f"ur10_a{i}" for i in range(1, 7))
#: Joint limits [rad]: +-2 pi, elbow +-pi.
UR10_LOWER = np.array([-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
UR10_UPPER = -UR10_LOWER
#: IK seed for the inverted mount: elbow bent, tool pointing at the table.
UR10_IK_SEED = (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0)
#: Home (the cell's keyframe ``home``): arm folded up under the ceiling, tool straight down about
#: 0.73 m above the table at (-0.10, 0.22), clear of the corner cameras' view of the pushable region.
#: Same shoulder/elbow/wrist branch as :data:`UR10_IK_SEED`.
UR10_HOME = (0.0, -2.8, 2.6, -1.3707963267948966, 1.5707963267948966, 0.0)
#: Joint speed limits [rad/s]: 120 deg/s (base, shoulder), 180 deg/s (elbow, wrists).
UR10_MAX_VELOCITY = tuple(np.deg2rad([120.0, 120.0, 180.0, 180.0, 180.0, 180.0]).tolist())

UR10 = ArmSpec(
    name="ur10",
    joints=UR10_JOINTS,
    actuators=UR10_ACTUATORS,
    tool_site="ur10_tcp",
    base_body="ur10_base",
    home=UR10_HOME,
    ik_seed=UR10_IK_SEED,
    max_velocity=UR10_MAX_VELOCITY,
    arm_bodies=("ur10_shoulder_link",),
    obstacle_bodies=("table", "walls", "cell_frame"),
    posture_cost=1e-3,
)


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def ur10_dh_fk(q: npt.ArrayLike, *, frames: bool = False) -> np.ndarray:
    """Forward kinematics of the UR-10 from its DH table (pure numpy, independent of MuJoCo).

    Args:
        q: joint angles (6,) [rad], ordered as :data:`UR10_JOINTS`.
        frames: if True return all DH frames (7, 4, 4) ``i2base`` (frame 0 = identity), else only
            ``flange2base`` (4, 4).
    """
    q = check_array(q, "q", (6,))
    t = np.eye(4)
    out = [t]
    for i in range(6):
        t = t @ _dh(q[i], UR10_DH_D[i], UR10_DH_A[i], UR10_DH_ALPHA[i])
        out.append(t)
    return np.stack(out) if frames else t


def base2world() -> np.ndarray:
    """(4, 4) pose of the arm's DH base frame in the cell's world frame."""
    return make_transform(UR10_MOUNT_ROTATION, UR10_MOUNT_POSITION)


def tcp2flange() -> np.ndarray:
    """(4, 4) pose of the tool point (approach = +x) in the flange frame."""
    return make_transform(TCP_IN_FLANGE_ROTATION, [0.0, 0.0, UR10_TCP_OFFSET])


def ur10_tcp_world(q: npt.ArrayLike) -> np.ndarray:
    """``tcp2world`` (4, 4) of the mounted arm for joints ``q`` (6,) [rad], from the DH table."""
    return base2world() @ ur10_dh_fk(q) @ tcp2flange()


def ur10_flange_world(q: npt.ArrayLike) -> np.ndarray:
    """``flange2world`` (4, 4) of the mounted arm for joints ``q`` (6,) [rad], from the DH table."""
    return base2world() @ ur10_dh_fk(q)


def _rigid_inv(t: np.ndarray) -> np.ndarray:
    inv = np.eye(4)
    inv[:3, :3] = t[:3, :3].T
    inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return inv


def _dh_inv(theta: float, i: int) -> np.ndarray:
    return _rigid_inv(_dh(theta, UR10_DH_D[i], UR10_DH_A[i], UR10_DH_ALPHA[i]))


@dataclass(frozen=True)
class AnalyticIKSolution:
    """One closed-form IK branch of the UR-10.

    Attributes:
        q: joint angles (6,) [rad], each in (-pi, pi] before wrapping toward a reference.
        shoulder: +1 / -1, which of the two shoulder solutions (sign of the acos term in q1).
        wrist: +1 / -1, sign of q5 (wrist flip).
        elbow: +1 / -1, sign of q3.
    """

    q: np.ndarray
    shoulder: int
    wrist: int
    elbow: int


def ur10_analytic_ik(flange2base: npt.ArrayLike, *, singular_tol: float = 1e-9) -> list[AnalyticIKSolution]:
    """All closed-form IK solutions (up to 8) of the UR-10 DH chain for a flange pose.

    Standard geometric solution of the UR family (spherical-free wrist: q1 from the wrist centre,
    q5 and q6 from the flange orientation, q2..q4 from a planar 3R problem). Solutions are not
    checked against the joint limits (every joint but the elbow spans +-2 pi; the elbow's +-pi
    always holds); at the wrist singularity (q5 = 0) q6 is set to 0.

    Args:
        flange2base: (4, 4) pose of DH frame 6 in the arm base frame.
    """
    t06 = check_array(flange2base, "flange2base", (4, 4))
    d4, d6 = UR10_DH_D[3], UR10_DH_D[5]
    a2, a3 = UR10_DH_A[1], UR10_DH_A[2]
    p05 = t06 @ np.array([0.0, 0.0, -d6, 1.0])
    r_xy = float(np.hypot(p05[0], p05[1]))
    if r_xy < d4:
        return []
    sols: list[AnalyticIKSolution] = []
    phi = np.arctan2(p05[1], p05[0])
    psi = np.arccos(np.clip(d4 / r_xy, -1.0, 1.0))
    t60 = _rigid_inv(t06)
    for s_sh in (1, -1):
        q1 = phi + s_sh * psi + np.pi / 2
        s1, c1 = np.sin(q1), np.cos(q1)
        c5 = (t06[0, 3] * s1 - t06[1, 3] * c1 - d4) / d6
        if abs(c5) > 1.0 + 1e-9:
            continue
        for s_wr in (1, -1):
            q5 = s_wr * np.arccos(np.clip(c5, -1.0, 1.0))
            s5 = np.sin(q5)
            if abs(s5) < singular_tol:
                q6 = 0.0
            else:
                q6 = np.arctan2((-t60[1, 0] * s1 + t60[1, 1] * c1) / s5, (t60[0, 0] * s1 - t60[0, 1] * c1) / s5)
            t14 = _dh_inv(q1, 0) @ t06 @ _dh_inv(q6, 5) @ _dh_inv(q5, 4)
            p13 = t14 @ np.array([0.0, -d4, 0.0, 1.0])
            p13 = p13[:3]
            n13 = float(np.linalg.norm(p13))
            c3 = (n13**2 - a2**2 - a3**2) / (2.0 * a2 * a3)
            if abs(c3) > 1.0 + 1e-9:
                continue
            for s_el in (1, -1):
                q3 = s_el * np.arccos(np.clip(c3, -1.0, 1.0))
                q2 = -np.arctan2(p13[1], -p13[0]) + np.arcsin(np.clip(a3 * np.sin(q3) / n13, -1.0, 1.0))
                t13 = _dh(q2, UR10_DH_D[1], a2, UR10_DH_ALPHA[1]) @ _dh(q3, UR10_DH_D[2], a3, UR10_DH_ALPHA[2])
                t34 = _rigid_inv(t13) @ t14
                q4 = np.arctan2(t34[1, 0], t34[0, 0])
                q = (np.array([q1, q2, q3, q4, q5, q6]) + np.pi) % (2 * np.pi) - np.pi
                sols.append(AnalyticIKSolution(q, s_sh, s_wr, s_el))
    return sols


def _dh_batch(theta: np.ndarray, i: int) -> np.ndarray:
    """DH transforms (N, 4, 4) of joint ``i`` for angles ``theta`` (N,) [rad]."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(UR10_DH_ALPHA[i]), math.sin(UR10_DH_ALPHA[i])
    t = np.zeros((theta.shape[0], 4, 4))
    t[:, 0, 0], t[:, 0, 1], t[:, 0, 2], t[:, 0, 3] = ct, -st * ca, st * sa, UR10_DH_A[i] * ct
    t[:, 1, 0], t[:, 1, 1], t[:, 1, 2], t[:, 1, 3] = st, ct * ca, -ct * sa, UR10_DH_A[i] * st
    t[:, 2, 1], t[:, 2, 2], t[:, 2, 3] = sa, ca, UR10_DH_D[i]
    t[:, 3, 3] = 1.0
    return t


def _rigid_inv_batch(t: np.ndarray) -> np.ndarray:
    inv = np.zeros_like(t)
    rt = np.swapaxes(t[:, :3, :3], 1, 2)
    inv[:, :3, :3] = rt
    inv[:, :3, 3] = -np.einsum("nij,nj->ni", rt, t[:, :3, 3])
    inv[:, 3, 3] = 1.0
    return inv


#: Branch flags (shoulder, wrist, elbow) of the 8 columns of :func:`ur10_analytic_ik_batch`.
BRANCHES = tuple((sh, wr, el) for sh in (1, -1) for wr in (1, -1) for el in (1, -1))


def ur10_analytic_ik_batch(flange2base: npt.ArrayLike, *, singular_tol: float = 1e-9
                           ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ur10_analytic_ik` for many flange poses at once (vectorised over poses and branches).

    Args:
        flange2base: (N, 4, 4) poses of DH frame 6 in the arm base frame.

    Returns:
        q (N, 8, 6) [rad] in (-pi, pi] (NaN where a branch has no solution) and valid (N, 8) bool;
        column k is branch :data:`BRANCHES` [k] = (shoulder, wrist, elbow), as the flags of
        :class:`AnalyticIKSolution`.
    """
    t06 = np.asarray(flange2base, dtype=float)
    if t06.ndim != 3 or t06.shape[1:] != (4, 4):
        raise ValueError(f"flange2base: expected shape (N, 4, 4), got {t06.shape}")
    n = t06.shape[0]
    d4, d6 = UR10_DH_D[3], UR10_DH_D[5]
    a2, a3 = UR10_DH_A[1], UR10_DH_A[2]
    q = np.full((n, 8, 6), np.nan)
    valid = np.zeros((n, 8), dtype=bool)
    p05 = t06[:, :3, 3] - d6 * t06[:, :3, 2]
    r_xy = np.hypot(p05[:, 0], p05[:, 1])
    ok0 = r_xy >= d4
    phi = np.arctan2(p05[:, 1], p05[:, 0])
    psi = np.arccos(np.clip(d4 / np.maximum(r_xy, 1e-300), -1.0, 1.0))
    t60 = _rigid_inv_batch(t06)
    k = 0
    for s_sh in (1, -1):
        q1 = phi + s_sh * psi + np.pi / 2
        s1, c1 = np.sin(q1), np.cos(q1)
        c5 = (t06[:, 0, 3] * s1 - t06[:, 1, 3] * c1 - d4) / d6
        ok1 = ok0 & (np.abs(c5) <= 1.0 + 1e-9)
        inv1 = _rigid_inv_batch(_dh_batch(q1, 0))
        for s_wr in (1, -1):
            q5 = s_wr * np.arccos(np.clip(c5, -1.0, 1.0))
            s5 = np.sin(q5)
            singular = np.abs(s5) < singular_tol
            s5_safe = np.where(singular, 1.0, s5)
            q6 = np.where(singular, 0.0,
                          np.arctan2((-t60[:, 1, 0] * s1 + t60[:, 1, 1] * c1) / s5_safe,
                                     (t60[:, 0, 0] * s1 - t60[:, 0, 1] * c1) / s5_safe))
            t14 = inv1 @ t06 @ _rigid_inv_batch(_dh_batch(q6, 5)) @ _rigid_inv_batch(_dh_batch(q5, 4))
            p13 = t14[:, :3, 3] - d4 * t14[:, :3, 1]
            n13 = np.linalg.norm(p13, axis=1)
            c3 = (n13**2 - a2**2 - a3**2) / (2.0 * a2 * a3)
            ok2 = ok1 & (np.abs(c3) <= 1.0 + 1e-9)
            for s_el in (1, -1):
                q3 = s_el * np.arccos(np.clip(c3, -1.0, 1.0))
                q2 = -np.arctan2(p13[:, 1], -p13[:, 0]) + np.arcsin(
                    np.clip(a3 * np.sin(q3) / np.maximum(n13, 1e-300), -1.0, 1.0))
                t13 = _dh_batch(q2, 1) @ _dh_batch(q3, 2)
                t34 = _rigid_inv_batch(t13) @ t14
                q4 = np.arctan2(t34[:, 1, 0], t34[:, 0, 0])
                qk = (np.stack([q1, q2, q3, q4, q5, q6], axis=1) + np.pi) % (2 * np.pi) - np.pi
                q[ok2, k] = qk[ok2]
                valid[:, k] = ok2
                k += 1
    return q, valid


def ur10_dh_fk_batch(q: npt.ArrayLike) -> np.ndarray:
    """``flange2base`` (N, 4, 4) of the DH chain for joint vectors ``q`` (N, 6) [rad] (vectorised FK)."""
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 6:
        raise ValueError(f"q: expected shape (N, 6), got {q.shape}")
    t = _dh_batch(q[:, 0], 0)
    for i in range(1, 6):
        t = t @ _dh_batch(q[:, i], i)
    return t


def wrap_toward(q: npt.ArrayLike, q_ref: npt.ArrayLike, lower: npt.ArrayLike = UR10_LOWER,
                upper: npt.ArrayLike = UR10_UPPER) -> np.ndarray:
    """Shift each angle of ``q`` by multiples of 2 pi to lie closest to ``q_ref`` within the limits."""
    q = np.asarray(q, dtype=float).copy()
    q_ref = np.asarray(q_ref, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    for i in range(q.size):
        best = q[i]
        for k in (-2, -1, 0, 1, 2):
            c = q[i] + 2 * np.pi * k
            if lo[i] - 1e-9 <= c <= hi[i] + 1e-9 and (not lo[i] - 1e-9 <= best <= hi[i] + 1e-9
                                                      or abs(c - q_ref[i]) < abs(best - q_ref[i])):
                best = c
        q[i] = best
    return q


#: Weights of the joint distance used to pick the IK branch closest to a reference posture.
BRANCH_WEIGHTS = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.2])


def ur10_ik_seeds(tcp2world: npt.ArrayLike, q_ref: npt.ArrayLike | None = None,
                  same_branch: bool = True) -> list[np.ndarray]:
    """Closed-form IK candidates (6,) [rad] for a **tool** pose in the world frame, best first.

    Candidates are wrapped toward ``q_ref`` (default :data:`UR10_IK_SEED`) and sorted by weighted
    joint distance to it; with ``same_branch`` those on ``q_ref``'s shoulder/elbow/wrist branch come
    first. Used as IK seeds (mink then polishes and verifies them) and as independent truth in tests.
    """
    tcp2world = check_array(tcp2world, "tcp2world", (4, 4))
    ref = np.asarray(UR10_IK_SEED if q_ref is None else q_ref, dtype=float)
    flange2base = np.linalg.inv(base2world()) @ tcp2world @ np.linalg.inv(tcp2flange())
    sols = ur10_analytic_ik(flange2base)
    ref_branch = _branch_of(ref)
    scored = []
    for s in sols:
        q = wrap_toward(s.q, ref)
        dist = float(np.sum(BRANCH_WEIGHTS * np.abs(q - ref)))
        off_branch = same_branch and (s.shoulder, s.wrist, s.elbow) != ref_branch
        scored.append((off_branch, dist, q))
    scored.sort(key=lambda x: (x[0], x[1]))
    return [q for _, _, q in scored]


def _branch_of(q: npt.ArrayLike) -> tuple[int, int, int]:
    """(shoulder, wrist, elbow) branch flags of a joint vector, as :func:`ur10_analytic_ik` labels them."""
    q = np.asarray(q, dtype=float)
    for s in ur10_analytic_ik(ur10_dh_fk(q)):
        d = (s.q - q + np.pi) % (2 * np.pi) - np.pi
        if np.all(np.abs(d) < 1e-6):
            return s.shoulder, s.wrist, s.elbow
    return 0, 0, 0


class UR10IKSolver(IKSolver):
    """:class:`~lfd.robots.ik.IKSolver` for the UR-10, seeded by the closed-form solution.

    For full 6-D targets the closed-form branches (nearest to ``q0``, or to the spec's ``ik_seed``
    when ``q0`` is None; same shoulder/elbow/wrist branch first) seed mink, which then only
    verifies/polishes them (usually 1 iteration). Position-only or axis targets, and targets whose
    closed-form seeds all fail, fall back to the generic solver. The mount pose and the tool offset
    are read from the cell's model, so the closed form follows the MJCF.
    """

    def __init__(self, cell: Cell, spec: ArmSpec = UR10, **kwargs: Any) -> None:
        super().__init__(cell, spec, **kwargs)
        data = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, data)
        base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)
        self._world2base = np.linalg.inv(make_transform(data.xmat[base].reshape(3, 3), data.xpos[base]))
        # tool pose in the flange frame: FK at q = 0 of the tool site vs the DH flange
        q_zero = np.zeros(spec.dof)
        pos, rot = self.fk(q_zero)
        flange2world0 = np.linalg.inv(self._world2base) @ ur10_dh_fk(q_zero)
        self._flange2tcp = np.linalg.inv(np.linalg.inv(flange2world0) @ make_transform(rot, pos))
        self._seed_branch: tuple[int, int, int] | None = None

    def closed_form_seeds(self, position: npt.ArrayLike, rotation: npt.ArrayLike,
                          q_ref: npt.ArrayLike | None = None) -> list[np.ndarray]:
        """Closed-form joint solutions (6,) [rad] of a world tool pose, best first (see
        :func:`ur10_ik_seeds`), wrapped into the joint limits toward ``q_ref``."""
        tcp2world = make_transform(check_array(rotation, "rotation", (3, 3)), check_array(position, "position", (3,)))
        flange2base = self._world2base @ tcp2world @ self._flange2tcp
        ref = np.asarray(self.spec.ik_seed if q_ref is None else q_ref, dtype=float)
        if q_ref is None:
            if self._seed_branch is None:
                self._seed_branch = _branch_of(ref)
            ref_branch = self._seed_branch
        else:
            ref_branch = _branch_of(ref)
        scored = []
        for sol in ur10_analytic_ik(flange2base):
            q = wrap_toward(sol.q, ref, self.lower, self.upper)
            off = (sol.shoulder, sol.wrist, sol.elbow) != ref_branch
            scored.append((off, float(np.sum(BRANCH_WEIGHTS * np.abs(q - ref))), q))
        scored.sort(key=lambda x: (x[0], x[1]))
        return [q for _, _, q in scored]

    def solve(self, position: npt.ArrayLike, rotation: npt.ArrayLike | None = None, *,
              axis: npt.ArrayLike | None = None, q0: npt.ArrayLike | None = None,
              max_iterations: int | None = None, restarts: int | None = None) -> IKResult:
        """As :meth:`IKSolver.solve`; 6-D targets are seeded by the closed form (see the class)."""
        if rotation is None:
            return super().solve(position, rotation, axis=axis, q0=q0, max_iterations=max_iterations,
                                 restarts=restarts)
        iterations = 0
        if q0 is not None:
            # warm start (e.g. along a straight line): a few mink iterations from q0 keep the branch
            res = super().solve(position, rotation, q0=q0, max_iterations=8, restarts=0)
            if res.success:
                return res
            iterations += res.iterations
        last: IKResult | None = None
        for seed in self.closed_form_seeds(position, rotation, q0):
            res = super().solve(position, rotation, q0=seed, max_iterations=20, restarts=0)
            iterations += res.iterations
            if res.success:
                return replace(res, iterations=iterations)
            last = res
        if last is None:
            # The closed form is complete: no branch means out of reach. A short generic run only
            # measures the residual for the report.
            res = super().solve(position, rotation, q0=q0, max_iterations=50, restarts=0)
            if res.success:  # numerically at the boundary of the workspace
                return res
            return replace(res, reason=res.reason + " (no closed-form solution)")
        res = super().solve(position, rotation, q0=q0, max_iterations=max_iterations, restarts=restarts)
        return replace(res, iterations=res.iterations + iterations)


class UR10ClosedForm:
    """The UR-10's closed-form IK in a cell's **world** frame for the tool site, vectorised over poses.

    The mount pose and the tool offset come from the kinematic model of an :class:`IKSolver` (so
    the closed form follows the MJCF); :meth:`from_ik` checks the DH chain against MuJoCo's forward
    kinematics on random joint vectors and returns None when they disagree (another arm, or an
    edited model), so callers can fall back to iterative IK.
    """

    def __init__(self, world2base: np.ndarray, flange2tcp: np.ndarray) -> None:
        self.world2base = np.asarray(world2base, dtype=float)
        self.flange2tcp = np.asarray(flange2tcp, dtype=float)
        self._base2world = np.linalg.inv(self.world2base)
        self._tcp2flange = np.linalg.inv(self.flange2tcp)

    @classmethod
    def from_ik(cls, ik: IKSolver, *, check: int = 8, tol: float = 1e-7) -> UR10ClosedForm | None:
        """The closed form of ``ik``'s arm, or None if it is not this UR-10 chain (FK check on
        ``check`` random joint vectors, tolerance ``tol`` [m] / [rad-ish matrix entries])."""
        if tuple(ik.spec.joints) != UR10_JOINTS:
            return None
        data = mujoco.MjData(ik.model)
        mujoco.mj_kinematics(ik.model, data)
        base = mujoco.mj_name2id(ik.model, mujoco.mjtObj.mjOBJ_BODY, ik.spec.base_body)
        if base < 0:
            return None
        world2base = np.linalg.inv(make_transform(data.xmat[base].reshape(3, 3), data.xpos[base]))
        q_zero = np.zeros(6)
        pos, rot = ik.fk(q_zero)
        flange2world0 = np.linalg.inv(world2base) @ ur10_dh_fk(q_zero)
        cf = cls(world2base, np.linalg.inv(np.linalg.inv(flange2world0) @ make_transform(rot, pos)))
        rng = np.random.default_rng(0)
        for q in rng.uniform(-np.pi, np.pi, (check, 6)):
            pos, rot = ik.fk(q)
            t = cf.fk_batch(q[None])[0]
            if np.max(np.abs(t[:3, 3] - pos)) > tol or np.max(np.abs(t[:3, :3] - rot)) > tol:
                return None
        return cf

    def fk_batch(self, q: npt.ArrayLike) -> np.ndarray:
        """``tcp2world`` (N, 4, 4) for joint vectors ``q`` (N, 6) [rad]."""
        return self._base2world @ ur10_dh_fk_batch(q) @ self._tcp2flange

    def ik_batch(self, positions: npt.ArrayLike, rotations: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """All branches for tool poses: ``positions`` (N, 3) [m, world], ``rotations`` (N, 3, 3) or
        one (3, 3) for all; returns q (N, 8, 6) [rad] in (-pi, pi] and valid (N, 8), columns as
        :data:`BRANCHES`."""
        p = np.asarray(positions, dtype=float).reshape(-1, 3)
        r = np.asarray(rotations, dtype=float)
        t = np.zeros((p.shape[0], 4, 4))
        t[:, :3, :3] = r
        t[:, :3, 3] = p
        t[:, 3, 3] = 1.0
        return ur10_analytic_ik_batch(self.world2base @ t @ self.flange2tcp)


__all__ = [
    "TCP_IN_FLANGE_ROTATION",
    "UR10",
    "UR10_ACTUATORS",
    "UR10_DH_A",
    "UR10_DH_ALPHA",
    "UR10_DH_D",
    "UR10_HOME",
    "UR10_IK_SEED",
    "UR10_JOINTS",
    "UR10_LOWER",
    "UR10_MAX_VELOCITY",
    "UR10_MOUNT_POSITION",
    "UR10_MOUNT_ROTATION",
    "UR10_TCP_OFFSET",
    "UR10_UPPER",
    "AnalyticIKSolution",
    "BRANCHES",
    "BRANCH_WEIGHTS",
    "UR10ClosedForm",
    "UR10IKSolver",
    "ur10_analytic_ik",
    "ur10_analytic_ik_batch",
    "ur10_dh_fk_batch",
    "ur10_ik_seeds",
    "wrap_toward",
    "base2world",
    "tcp2flange",
    "ur10_dh_fk",
    "ur10_flange_world",
    "ur10_tcp_world",
]
