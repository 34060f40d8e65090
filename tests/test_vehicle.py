import math

import numpy as np
import pytest

from letsdrive_plugin.physics.vehicle import CarState, VehicleParams, bicycle_step

P = VehicleParams()


def test_straight_line_at_constant_speed():
    car = CarState(1.0, 2.0, math.radians(30), v=1.0)
    for _ in range(50):
        car.step(0.0, 0.0, 0.1, P)
    assert car.x == pytest.approx(1.0 + 5.0 * math.cos(math.radians(30)), abs=1e-9)
    assert car.y == pytest.approx(2.0 + 5.0 * math.sin(math.radians(30)), abs=1e-9)


@pytest.mark.parametrize("steer_deg", [5.0, -20.0, 35.0])
def test_constant_steer_follows_the_closed_form_arc(steer_deg):
    steer = math.radians(steer_deg)
    radius = P.wheelbase / math.tan(steer)
    car = CarState(0.0, 0.0, 0.0, v=1.2)
    t = 0.0
    for _ in range(37):
        car.step(steer, 0.0, 0.3, P)
        t += 0.3
    phi = 1.2 * t / radius  # heading swept along the arc
    assert car.x == pytest.approx(radius * math.sin(phi), abs=1e-9)
    assert car.y == pytest.approx(radius * (1 - math.cos(phi)), abs=1e-9)
    assert car.yaw == pytest.approx(math.atan2(math.sin(phi), math.cos(phi)), abs=1e-9)
    # Every pose lies on the circle about the turning centre (0, R).
    assert math.hypot(car.x, car.y - radius) == pytest.approx(abs(radius), abs=1e-9)


def test_speed_and_steer_are_clipped():
    x, y, yaw, v = bicycle_step(0.0, 0.0, 0.0, 1.4, 2.0, 5.0, 0.1, P.wheelbase, P.max_steer, P.max_speed)
    assert v == P.max_speed
    # Steering beyond 35 degrees acts as 35 degrees.
    ref = bicycle_step(0.0, 0.0, 0.0, 1.4, P.max_steer, 5.0, 0.1, P.wheelbase, P.max_steer, P.max_speed)
    assert (x, y, yaw) == ref[:3]
    assert bicycle_step(0, 0, 0, 0.2, 0, -5.0, 0.1, P.wheelbase, P.max_steer, P.max_speed)[3] == 0.0


def test_position_moves_with_the_speed_before_the_update():
    x, _, _, v = bicycle_step(0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.3, P.wheelbase, P.max_steer, P.max_speed)
    assert x == pytest.approx(0.3) and v == pytest.approx(1.3)


def test_heading_stays_wrapped():
    car = CarState(0, 0, 3.1, v=1.5)
    for _ in range(500):
        car.step(P.max_steer, 0.0, 0.1, P)
        assert -math.pi <= car.yaw <= math.pi


def test_discs_cover_the_footprint():
    offsets, radii = P.discs()
    xs, ys = np.meshgrid(np.linspace(-P.rear, P.front, 45), np.linspace(-P.half_width, P.half_width, 21))
    pts = np.stack([xs.ravel(), ys.ravel()], 1)
    d = np.hypot(pts[:, None, 0] - offsets[None], pts[:, None, 1])
    assert np.all((d <= radii[None]).any(axis=1))


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError):
        VehicleParams(wheelbase=-1)
    with pytest.raises(ValueError):
        VehicleParams(max_steer=math.radians(95))
