"""The analytical (limit-surface) push model against the theory's own closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.push_physics import (
    LimitSurfacePushModel,
    PushedBody,
    Pusher,
    box_outline,
    ellipse_outline,
    limit_surface_c,
    quasi_static_twist,
    simulate_push,
)

BOX = box_outline(0.04, 0.02)
BRICK = PushedBody("box", BOX, limit_surface_c(BOX))


def test_limit_surface_c_of_a_disc_is_two_thirds_of_its_radius() -> None:
    # mean distance of a uniform disc from its centre: 2R/3
    assert limit_surface_c(ellipse_outline(0.03, 0.03, n=96), grid=201) == pytest.approx(0.02, rel=0.01)


def test_sticking_twist_moves_the_contact_with_the_pusher() -> None:
    r, n = np.array([-0.03, 0.01]), np.array([1.0, 0.0])
    v, w, stick = quasi_static_twist(r, n, mu=1.0, c=0.02)
    assert stick
    contact_velocity = v + w * np.array([-r[1], r[0]])
    np.testing.assert_allclose(contact_velocity, [1.0, 0.0], atol=1e-12)
    # the force (parallel to v on the ellipsoidal limit surface) is inside the friction cone
    assert abs(np.arctan2(v[1], v[0])) <= np.arctan(1.0)


def test_sliding_twist_keeps_up_along_the_normal_with_the_force_on_the_cone_edge() -> None:
    r, n = np.array([-0.03, 0.02]), np.array([1.0, 0.0])
    v, w, stick = quasi_static_twist(r, n, mu=0.1, c=0.02)
    assert not stick
    contact_velocity = v + w * np.array([-r[1], r[0]])
    assert contact_velocity @ n == pytest.approx(1.0)
    assert abs(np.arctan2(v[1], v[0])) == pytest.approx(np.arctan(0.1))


def test_a_centred_push_on_a_symmetric_object_translates_straight() -> None:
    pusher = Pusher(half_width=0.011, lead=0.01, friction=0.8, approach=0.10)
    out = simulate_push(BRICK, pusher, yaw=0.0, distance=0.10)
    assert out.contact
    assert out.side == pytest.approx(0.0, abs=1e-9) and out.turn == pytest.approx(0.0, abs=1e-9)
    # the face meets the back face (0.04 behind the centre) and carries it to the face's end, 0.11 past it
    assert out.along == pytest.approx(0.10 + 0.01 + 0.04, abs=1e-6)


@pytest.mark.parametrize("offset", [0.015, -0.015])
def test_an_off_centre_push_turns_the_object_away_from_the_pushed_side(offset: float) -> None:
    # centre to the left of the push line: the pusher meets it right of its centre of mass; the moment
    # r x f of a push along +x at a contact right of the centre is positive: the object turns
    # counter-clockwise (and the other way round)
    pusher = Pusher(half_width=0.002, lead=0.0, friction=0.8, approach=0.10)
    out = simulate_push(BRICK, pusher, yaw=0.0, distance=0.02, offset=offset)
    assert out.contact
    assert np.sign(out.turn) == np.sign(offset)
    assert out.along > 0


def test_a_push_of_zero_length_moves_nothing() -> None:
    pusher = Pusher(approach=0.10)
    out = simulate_push(BRICK, pusher, yaw=0.3, distance=-0.10)
    assert not out.contact and (out.along, out.side, out.turn) == (0.0, 0.0, 0.0)


def test_a_push_that_stops_short_of_the_object_moves_nothing() -> None:
    out = simulate_push(BRICK, Pusher(lead=0.0127), yaw=0.0, distance=-0.06)
    assert not out.contact and out.along == 0.0


def test_a_rolling_ball_rolls_on_by_its_closed_form() -> None:
    ball = PushedBody("ball", ellipse_outline(0.035, 0.035), 0.02, rolls=True, radius=0.035, rolling_friction=0.001)
    pusher = Pusher(lead=0.0, approach=0.10, speed=0.25)
    out = simulate_push(ball, pusher, yaw=0.0, distance=0.10)
    a = 0.001 * 9.81 / (0.035 * 1.4)
    # released at the line's middle (the tool point over the start centre) at the peak speed
    assert out.along == pytest.approx(0.035 + 0.25 ** 2 / (2 * a), rel=1e-6)
    assert out.side == 0.0
    sticky = PushedBody("ball", ellipse_outline(0.035, 0.035), 0.02, rolls=True, radius=0.035, rolling_friction=1.0)
    assert simulate_push(sticky, pusher, 0.0, 0.10).along == pytest.approx(0.10 + 0.035, rel=1e-6)


def test_the_model_predicts_in_the_world_frame_and_averages_an_unknown_yaw() -> None:
    model = LimitSurfacePushModel(BRICK, Pusher(lead=0.0), step=2e-3, yaw_samples=4)
    end = model.predict([0.1, 0.2], np.pi / 2, 0.10, object_yaw=np.pi / 2)
    np.testing.assert_allclose(end, [0.1, 0.2 + 0.10 + 0.04], atol=1e-6)
    unknown = model.predict(np.zeros((2, 2)), [0.0, 0.0], [0.1, 0.1])
    np.testing.assert_allclose(unknown[0], model.table(0.1).mean(axis=0), atol=1e-12)
    cal = model.calibrated([0.0], [0.1], [0.16], object_yaw=[0.0])
    assert cal.along_offset == pytest.approx(0.16 - 0.14, abs=1e-6)


def test_bad_outlines_are_refused_with_the_reason() -> None:
    with pytest.raises(InvalidInputError, match="convex"):
        PushedBody("x", BOX[::-1], 0.02)
    with pytest.raises(InvalidInputError, match="c: expected"):
        PushedBody("x", BOX, 0.0)


def test_the_scene_facts_match_the_mjcf() -> None:
    import mujoco

    from lfd.paths import assets_dir
    from lfd.tasks.ur10 import push_physics_facts as facts

    m = mujoco.MjModel.from_xml_path(str(assets_dir() / "ur10_push_cell.xml"))

    def size(name: str) -> np.ndarray:
        return m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)]

    np.testing.assert_allclose(size("brick_geom")[:2], facts.BRICK_HALF)
    np.testing.assert_allclose(size("duck_body")[:2], facts.DUCK_BODY_SEMI)
    assert size("duck_base")[0] == pytest.approx(facts.DUCK_BASE_RADIUS)
    assert size("ball_geom")[0] == pytest.approx(facts.BALL_RADIUS)
    pad = size("ur10_pad_left")
    assert 2 * pad[1] == pytest.approx(facts.PAD_HALF_WIDTH)
    assert (pad[0] - (0.165 - 0.153) + pad[2]) * np.cos(np.pi / 4) == pytest.approx(facts.PAD_LEAD)
    pad_f = m.geom_friction[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ur10_pad_left")][0]
    assert pad_f == pytest.approx(facts.PAD_FRICTION)
    ball = facts.pushed_body("ball", "rubber")
    assert ball.rolls and ball.rolling_friction == pytest.approx(0.004)
    with pytest.raises(InvalidInputError, match="can"):
        facts.pushed_body("can", "wood")
