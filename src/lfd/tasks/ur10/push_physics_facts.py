"""The analytical push model of each object/surface pair, built from the cell's MJCF facts (no fitting).

Facts (``assets/mjcf/ur10_push_cell.xml``, ``assets/mjcf/ur10/arm.xml``; MuJoCo combines two geoms'
friction by their element-wise maximum; ``tests/test_push_physics.py`` checks these numbers against the
compiled model):

* **brick**: an 8 x 4 cm box footprint (``brick_geom`` half sizes 0.04 x 0.02 m), uniform pressure over it;
  the pusher meets the same box.
* **duck**: it stands on its base disc (``duck_base``, radius 0.04 m: the support footprint); the pusher
  meets its body (``duck_body``, an ellipsoid of semi-axes 0.052 x 0.04 m in the plane, centred over the
  base). The centre of mass lies 3 mm towards the head of the outline's centre; the model puts it at the
  centre.
* **ball**: a rolling sphere of radius 0.035 m; rolling friction max(0.0, surface) = 0.001 m on wood,
  0.004 m on rubber.
* **pusher**: the two finger pads side by side (``ur10_pad_left/right``, together 2.2 cm wide across the
  push: half-width 0.011 m), pad friction 0.8 (above every object's 0.3-0.35, so 0.8 acts); tilted 45 deg
  down, the pads' leading edge is 0.0127 m ahead of the tool point along the push (the corner at +7 mm along
  the approach axis and -11 mm across it: (0.007 + 0.011) cos 45 deg).
* **push**: the tool point starts 0.10 m behind the object's vision centre and runs ``distance`` past it on a
  minimum-jerk line of peak speed 0.25 m/s (``CollectionConfig.push_speed``).

The support friction (0.4 wood, 1.0 rubber) cancels in the quasi-static model (it scales the limit surface,
not its shape): for the brick and the duck, wood and rubber give the same prediction.
"""

from __future__ import annotations

import numpy as np

from lfd.learn.push_physics import (
    LimitSurfacePushModel,
    PushedBody,
    Pusher,
    box_outline,
    ellipse_outline,
    limit_surface_c,
)
from lfd.sim.ur10_scene import SURFACES, get_object
from lfd.tasks.ur10.collection.config import CollectionConfig
from lfd.tasks.ur10.push_primitive import PushCommand
from lfd.validation import check_choice

BRICK_HALF = (0.04, 0.02)
DUCK_BODY_SEMI = (0.052, 0.04)
DUCK_BASE_RADIUS = 0.04
BALL_RADIUS = get_object("ball").radius
BALL_OWN_ROLLING = 0.0
PAD_HALF_WIDTH = 0.011
PAD_FRICTION = 0.8
PAD_LEAD = (0.007 + 0.011) * np.cos(np.pi / 4)
PHYSICS_OBJECTS = ("ball", "brick", "duck")


def pushed_body(object_name: str, surface: str) -> PushedBody:
    """The :class:`PushedBody` of a study object on ``surface`` from the facts above."""
    name = check_choice(object_name, list(PHYSICS_OBJECTS), "object for the analytical push model")
    get_object(name)
    surf = SURFACES[check_choice(surface, sorted(SURFACES), "surface")]
    if name == "brick":
        out = box_outline(*BRICK_HALF)
        return PushedBody("brick", out, limit_surface_c(out))
    if name == "duck":
        return PushedBody("duck", ellipse_outline(*DUCK_BODY_SEMI),
                          limit_surface_c(ellipse_outline(DUCK_BASE_RADIUS, DUCK_BASE_RADIUS)))
    disc = ellipse_outline(BALL_RADIUS, BALL_RADIUS)
    return PushedBody("ball", disc, limit_surface_c(disc), rolls=True, radius=BALL_RADIUS,
                      rolling_friction=max(BALL_OWN_ROLLING, float(surf.friction[2])))


def physics_model(object_name: str, surface: str, *, speed: float = CollectionConfig.push_speed,
                  approach: float = PushCommand.approach_offset, step: float = 1e-3) -> LimitSurfacePushModel:
    """The analytical push model of ``object_name`` on ``surface`` (push line peak ``speed`` [m/s], the tool
    starting ``approach`` [m] behind the centre, integrated in ``step`` [m] of pusher travel)."""
    pusher = Pusher(half_width=PAD_HALF_WIDTH, lead=float(PAD_LEAD), friction=PAD_FRICTION, approach=approach,
                    speed=speed)
    return LimitSurfacePushModel(pushed_body(object_name, surface), pusher, step=step)


__all__ = ["PHYSICS_OBJECTS", "physics_model", "pushed_body"]
