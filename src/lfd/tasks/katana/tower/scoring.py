"""Scoring a build from the truth: read only inside ``cell.scoring()``, after the build, never by decisions.

A block counts as **stacked** (:func:`score_tower`) when, at the end of the wait, it is

- on the tower: its centre within :data:`AXIS_TOL` of the tower axis, tilted by at most :data:`TILT_TOL`, and
  its bottom within :data:`LEVEL_TOL` of the top of the stacked block below it (or of the table, for the
  first): a chain from the table up, so a block above a gap or a fallen block does not count;
- at rest: its centre slower than :data:`REST_SPEED` and its rotation slower than :data:`REST_SPIN`;
- released: no contact with the gripper (fingers or gripper link).

The tower **stood** when every block on the tower at the start of the wait is still stacked at its end
and none of them moved more than ``moved_tol`` during the wait. World frame [m].
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, block_info
from lfd.tasks.katana.tower.config import UNKNOWN_BLOCK, Estimate

#: Largest horizontal distance [m] of a stacked block's centre from the tower axis.
AXIS_TOL = 0.02
#: Largest gap or overlap [m] between a stacked block's bottom and the top of its support.
LEVEL_TOL = 0.01
#: Largest tilt [rad] of a stacked block's vertical axis (10 degrees).
TILT_TOL = float(np.radians(10.0))
#: At rest: centre speed below this [m/s] and angular speed below :data:`REST_SPIN` [rad/s].
REST_SPEED = 0.005
REST_SPIN = 0.1
#: The bodies whose contact with a block means it is still held.
GRIPPER_BODY = "katana_gripper_link"
#: The tolerances, as written into metrics.json.
TOLERANCES = {"axis_m": AXIS_TOL, "level_m": LEVEL_TOL, "tilt_rad": TILT_TOL, "rest_speed_m_s": REST_SPEED,
              "rest_spin_rad_s": REST_SPIN}


def true_positions(cell: Cell, names: list[str]) -> dict[str, np.ndarray]:
    """True body positions (3,) [m, world] of ``names``, read inside :meth:`~lfd.sim.cell.Cell.scoring`."""
    with cell.scoring():
        return {n: cell.body_pose(n).position.copy() for n in names}


def true_states(cell: Cell, names: list[str]) -> dict[str, dict[str, Any]]:
    """Per body: position (3,) [m], tilt [rad] of its z axis from the vertical, linear and angular speed
    [m/s, rad/s], and whether it touches the gripper; read inside :meth:`~lfd.sim.cell.Cell.scoring`."""
    out: dict[str, dict[str, Any]] = {}
    with cell.scoring():
        grip = cell.body_geoms([GRIPPER_BODY])
        vel = np.zeros(6)
        for n in names:
            pose = cell.body_pose(n)
            w, x, y, z = pose.quat / np.linalg.norm(pose.quat)
            up_z = 1.0 - 2.0 * (x * x + y * y)  # world z of the body's z axis
            mujoco.mj_objectVelocity(cell.model, cell.data, mujoco.mjtObj.mjOBJ_BODY, cell.body_id(n), vel, 0)
            out[n] = {"position": pose.position.copy(), "tilt_rad": float(np.arccos(np.clip(up_z, -1.0, 1.0))),
                      "speed_m_s": float(np.linalg.norm(vel[3:])), "spin_rad_s": float(np.linalg.norm(vel[:3])),
                      "held": bool(cell.contacts_between(grip, cell.body_geoms([n])))}
    return out


def on_tower(states: dict[str, dict[str, Any]], spot: np.ndarray) -> list[str]:
    """The chain of blocks on the tower, bottom first (axis, tilt and level tolerances; see the module)."""
    near = sorted((n for n, s in states.items() if n in BLOCKS
                   and np.linalg.norm(s["position"][:2] - spot[:2]) <= AXIS_TOL and s["tilt_rad"] <= TILT_TOL),
                  key=lambda n: float(states[n]["position"][2]))
    chain, top = [], float(spot[2])
    for n in near:
        h = block_info(n).height
        if abs(float(states[n]["position"][2]) - h / 2 - top) > LEVEL_TOL:
            break
        chain.append(n)
        top = float(states[n]["position"][2]) + h / 2
    return chain


def score_tower(before: dict[str, dict[str, Any]], after: dict[str, dict[str, Any]], spot: np.ndarray,
                moved_tol: float = 0.01) -> dict[str, Any]:
    """Score from :func:`true_states` at the start (``before``) and end (``after``) of the wait.

    Returns ``stacked`` (names, bottom first: on the tower, at rest and released at the end), ``height_m``
    (top of the highest stacked block above the table), ``stood``, ``moved_m`` per body and ``blocks``
    (per block: on the tower, at rest, released, stacked)."""
    chain_after = on_tower(after, spot)
    stacked = []
    blocks: dict[str, dict[str, Any]] = {}
    for n, s in after.items():
        if n not in BLOCKS:
            continue
        at_rest = s["speed_m_s"] < REST_SPEED and s["spin_rad_s"] < REST_SPIN
        blocks[n] = {"on_tower": n in chain_after, "at_rest": bool(at_rest), "released": not s["held"],
                     "axis_offset_m": float(np.linalg.norm(s["position"][:2] - spot[:2])),
                     "tilt_rad": s["tilt_rad"], "speed_m_s": s["speed_m_s"]}
    for n in chain_after:  # the chain holds while its blocks are at rest and released
        if not (blocks[n]["at_rest"] and blocks[n]["released"]):
            break
        stacked.append(n)
    for n in blocks:
        blocks[n]["stacked"] = n in stacked
    height = max((float(after[n]["position"][2]) + block_info(n).height / 2 - float(spot[2]) for n in stacked),
                 default=0.0)
    moved = {n: float(np.linalg.norm(after[n]["position"] - before[n]["position"])) for n in after}
    chain_before = on_tower(before, spot)
    stood = bool(stacked) and all(n in stacked for n in chain_before) and all(moved[n] <= moved_tol for n in stacked)
    return {"stacked": stacked, "height_m": float(height), "moved_m": moved,
            "max_moved_m": max((moved[n] for n in chain_before or stacked), default=0.0),
            "stood": stood, "blocks": blocks, "on_tower_before_wait": chain_before}


#: A nudge counts as noticed when the placement check's measured offset of the top from the axis is within
#: this [m] of the true one.
NUDGE_SEEN_TOL = 0.004


def noticed(records: list[dict[str, Any]], events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Scoring: each applied disturbance (the disturber's truth ``records``) with whether and how the build's
    log ``events`` show it was noticed: for a moved or knocked block, a ``tracked`` retarget or a ``moved``
    event about it after the disturbance and before its next grasp (``noticed_after_s``, ``retargeted``,
    ``sensors``); for a nudge, the next placement check's measured offset (``check_offset_m``, noticed within
    :data:`NUDGE_SEEN_TOL` of the truth) and whether the top was re-placed (``repaired``)."""
    out = []
    times = [r["t"] for r in records]
    for i, r in enumerate(records):
        r = dict(r)
        t_next = min((t for t in times[i + 1:] if t > r["t"]), default=np.inf)
        if "skipped" in r:
            out.append(r)
            continue
        later = [e for e in events if e["t"] >= r["t"] - 1e-9 and e.get("label") == r["block"]]
        if r["kind"] == "nudge":
            chk = next((e for e in later if e["kind"] == "placement"), None)
            off = None if chk is None else chk.get("xy_error_m")
            r["check_offset_m"] = off
            r["noticed"] = off is not None and abs(off - r["axis_offset_after_m"]) <= NUDGE_SEEN_TOL
            r["repaired"] = any(e["kind"] == "repair" and e["t"] < t_next for e in later)
        else:
            t_grasp = next((e["t"] for e in later if e["kind"] == "grasp"), np.inf)
            seen = [e for e in later if e["t"] <= t_grasp and ((e["kind"] == "tracked" and e.get("retarget"))
                    or (e["kind"] == "moved" and (e.get("found") or e.get("seen"))))]
            r["noticed"] = bool(seen)
            r["noticed_after_s"] = round(seen[0]["t"] - r["t"], 3) if seen else None
            r["retargeted"] = any(e["kind"] == "tracked" for e in seen)
            r["sensors"] = sorted({"wrist (tracking)" if e["kind"] == "tracked" else e["sensor"] for e in seen})
        out.append(r)
    return out


def match_recognition(layout: dict[str, tuple[np.ndarray, float]], ests: list[Estimate]) -> tuple[dict[str, str], int]:
    """Scoring: for every scattered object, the label given to the estimate nearest its true position."""
    out, correct = {}, 0
    for name, (pos, _) in layout.items():
        best = min(ests, key=lambda e: float(np.linalg.norm(e.xy - pos[:2])), default=None)
        lab = "not detected" if best is None or np.linalg.norm(best.xy - pos[:2]) > 0.03 else best.label
        expected = "unknown" if name == UNKNOWN_BLOCK else name
        out[name] = lab
        correct += lab == expected
    return out, correct


__all__ = ["AXIS_TOL", "LEVEL_TOL", "REST_SPEED", "REST_SPIN", "TILT_TOL", "TOLERANCES", "match_recognition",
           "noticed", "on_tower", "score_tower", "true_positions", "true_states"]
