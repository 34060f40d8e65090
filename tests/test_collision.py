import math

import numpy as np

from letsdrive_plugin.physics.collision import (
    footprint_outline,
    hits_building,
    pedestrians_hit,
    touched_side,
)
from sumo_scenarios import load_scenario

F, R, W = 3.6, 0.8, 0.95


def test_pedestrian_discs_against_the_oriented_footprint():
    yaw = math.radians(30)
    c, s = math.cos(yaw), math.sin(yaw)

    def at(lon, lat):  # car frame -> world
        return [10 + c * lon - s * lat, 5 + s * lon + c * lat]

    peds = np.array([at(3.6 + 0.24, 0.0), at(3.6 + 0.26, 0.0), at(1.0, 0.95 + 0.2), at(1.0, -1.25),
                     at(-0.8 - 0.1, 0.5), at(3.6 + 0.15, 0.95 + 0.15), at(3.6 + 0.2, 0.95 + 0.2)])
    hits = pedestrians_hit(10.0, 5.0, yaw, F, R, W, peds, 0.25)
    assert list(hits) == [0, 2, 4, 5]


def test_footprint_against_buildings():
    sc = load_scenario("cross-10")
    args = (F, R, W, sc.grid)
    assert not hits_building(0.0, 0.0, 0.3, *args)  # junction centre
    assert not hits_building(-15.0, -2.5, 0.0, *args)  # in the west arm, along the road
    assert not hits_building(-15.0, -2.5, math.pi / 2, *args)  # across the 10 m road the 4.4 m car fits ...
    assert hits_building(-15.0, 2.0, math.pi / 2, *args)  # ... but not 2 m north of the centre line ...
    assert hits_building(-15.0, -4.5, 0.0, *args)  # ... nor 0.5 m from the kerb ...
    assert hits_building(-12.0, -12.0, 0.0, *args)  # ... nor inside a block


def test_outline_points_are_on_the_footprint():
    pts = footprint_outline(1.0, 2.0, 0.7, F, R, W, 0.5)
    c, s = math.cos(0.7), math.sin(0.7)
    lon = c * (pts[:, 0] - 1) + s * (pts[:, 1] - 2)
    lat = -s * (pts[:, 0] - 1) + c * (pts[:, 1] - 2)
    on_edge = np.isclose(lon, F) | np.isclose(lon, -R) | np.isclose(np.abs(lat), W)
    assert on_edge.all() and len(pts) >= 4 * 2
    assert np.max(np.hypot(*np.diff(pts, axis=0).T)) <= 0.5 + 1e-9


def test_the_touched_side_is_the_nearest_with_its_normal_toward_the_point():
    yaw = math.radians(90)  # heading north: the car's left is west

    def at(lon, lat):
        return 10 - lat, 5 + lon

    for (lon, lat), side, normal in (((3.8, 0.1), "front", (1, 0)), ((3.4, 0.0), "front", (1, 0)),
                                     ((-0.9, -0.2), "rear", (-1, 0)), ((1.0, 0.85), "left", (0, 1)),
                                     ((2.0, -1.1), "right", (0, -1))):
        got, point, n = touched_side(*at(lon, lat), 10.0, 5.0, yaw, F, R, W)
        assert got == side and np.allclose(n, normal, atol=1e-9)
        assert -R <= point[0] <= F and abs(point[1]) <= W
