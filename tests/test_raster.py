"""History images: the fast rasteriser equals the paper's 1024-pixel pyramid construction."""
import cv2
import numpy as np
import pytest

from letsdrive_plugin.features.raster import (
    CAR_CHANNELS,
    PATH_CHANNEL,
    History,
    HistoryLayout,
    HistoryRaster,
    history_window,
    pyramid_operator,
)
from sumo_scenarios import load_scenario


@pytest.fixture(scope="module")
def raster():
    return HistoryRaster(load_scenario("test-five-arm"))


def _random_history(rng, n_peds=25):
    x, y, yaw = rng.uniform(-12, 12), rng.uniform(-12, 12), rng.uniform(-np.pi, np.pi)
    steps = np.arange(4)[:, None] * 0.4
    cars = np.column_stack([x - steps[:, 0] * np.cos(yaw), y - steps[:, 0] * np.sin(yaw),
                            np.full(4, yaw) + rng.normal(0, 0.05, 4)])
    peds = rng.uniform(-19.9, 19.9, (4, n_peds, 2))
    peds[:, :3] = np.inf  # absent pedestrians
    # A smooth path ahead (0.2 m spacing, a gentle turn), cut where it leaves the window.
    heading = yaw + np.cumsum(np.full(150, rng.uniform(-0.02, 0.02)))
    path = np.column_stack([x, y]) + np.cumsum(0.2 * np.column_stack([np.cos(heading), np.sin(heading)]), 0)
    inside = np.all(np.abs(path) < 19.9, axis=1)
    return cars, peds, path[: np.argmin(inside) if not inside.all() else len(path)]


def test_pyramid_operator_is_five_opencv_pyrdowns():
    img = np.random.default_rng(0).random((1024, 1024)).astype(np.float32)
    ref = img
    for _ in range(5):
        ref = cv2.pyrDown(ref)
    a = pyramid_operator(1024, 5)
    assert a.shape == (32, 1024)
    assert np.abs(a @ img @ a.T - ref).max() < 1e-5


def test_images_equal_the_opencv_pyramid_reference(raster):
    rng = np.random.default_rng(1)
    for _ in range(12):
        cars, peds, path = _random_history(rng)
        fast, ref = raster.image(cars, peds, path), raster.reference(cars, peds, path)
        assert fast.shape == (9, 32, 32) and fast.dtype == np.float32
        assert np.abs(fast - ref).max() < 1e-5
        assert 0.0 <= fast.min() and fast.max() <= 1.0 + 1e-6


def test_channels_hold_what_the_layout_says(raster):
    cars = np.array([[-10.0, -2.0, 0.0]] * 4)
    cars[:, 0] -= np.arange(4) * 2.0  # driving east, newest first
    peds = np.full((4, 2, 2), np.inf)
    peds[0, 0] = (5.0, 5.0)
    img = raster.image(cars, peds, np.array([[-10.0, -2.0], [15.0, -2.0]]))
    cell = HistoryLayout()

    def peak(ch):
        return np.unravel_index(np.argmax(ch), ch.shape)

    r, c = peak(img[0] - raster.static)  # the pedestrian at (5, 5): column 20, row 12 of 32
    assert (r, c) == (int((20 - 5) / 40 * cell.size), int((5 + 20) / 40 * cell.size))
    assert np.allclose(img[1], raster.static)  # nobody at t-1
    assert img[PATH_CHANNEL][:, 24].max() > 0.5 and img[PATH_CHANNEL][:, 2].max() == 0  # path x in [-10, 15]
    centres = [np.average(np.arange(32), weights=img[ch].sum(0)) for ch in CAR_CHANNELS]
    assert np.all(np.diff(centres) < 0)  # the footprint at t is east of the one at t-1, ...


def test_one_function_serves_batches_and_the_tracked_history(raster):
    rng = np.random.default_rng(2)
    cars, peds, path = _random_history(rng)
    batch = raster.images(np.stack([cars, cars]), np.stack([peds, peds]), path, np.array([0, 40]))
    assert np.array_equal(batch[0], raster.image(cars, peds, path))
    assert np.array_equal(batch[1], raster.image(cars, peds, path[40:]))
    history = History(4)
    seq_cars, seq_peds = cars[::-1], peds[::-1]  # oldest first
    history.push(seq_cars[0], seq_peds[0])
    c, p = history.arrays()
    assert np.array_equal(c, np.repeat(seq_cars[:1], 4, 0))  # a short history repeats its oldest frame
    for k in range(1, 4):
        history.push(seq_cars[k], seq_peds[k])
    c, p = history.arrays()
    assert np.array_equal(c, cars) and np.array_equal(p, peds)
    wc, wp = history_window(seq_cars, seq_peds, 3, 4)
    assert np.array_equal(wc, c) and np.array_equal(wp, p)


def test_a_search_particle_draws_like_the_world_it_came_from():
    """The tree's history (particle rows of a node and its ancestors) and the simulator's give
    the same image when they hold the same car and pedestrians."""
    from letsdrive_plugin.driving.layout import CAR_COLS, PED_COLS, state_history

    sc = load_scenario("cross-10")
    raster = HistoryRaster(sc)
    rng = np.random.default_rng(5)
    cars, peds, path = _random_history(rng, n_peds=6)
    peds[:, :3] = rng.uniform(-15, 15, (4, 3, 2))  # all six present
    rows = np.zeros((4, CAR_COLS + PED_COLS * 8))
    rows[:, :3] = cars
    for j in range(8):
        b = CAR_COLS + PED_COLS * j
        if j < 6:
            rows[:, b:b + 2] = peds[:, j]
            rows[:, b + 3] = 1.0  # an intention
        else:
            rows[:, b + 3] = -1.0  # an empty slot
    c, p = state_history(rows, 8)
    assert np.isinf(p[:, 6:]).all()
    assert np.array_equal(raster.image(c, p, path), raster.image(cars, peds, path))


def test_an_ego_window_is_the_world_window_seen_from_the_car(raster):
    """Heading north from (0, -10), the car's window (30 m ahead, 10 m behind) is the map square:
    the same pixels in every moving channel, the resampled buildings close to the drawn ones."""
    ego = HistoryRaster(load_scenario("test-five-arm"), HistoryLayout.ego())
    cars, peds, path = _random_history(np.random.default_rng(3))
    cars[:, 0], cars[:, 1], cars[:, 2] = 0.0, -10.0 - 0.5 * np.arange(4), np.pi / 2
    world, mine = raster.image(cars, peds, path), ego.image(cars, peds, path)
    moving = [c for c in range(9) if c not in (0, 1, 2, 3)]
    assert np.array_equal(world[moving], mine[moving])
    statics = ego.statics(ego.frames(cars[None]))[0]
    assert np.abs(statics - raster.static)[1:-1, 1:-1].max() < 0.15  # the border row: OpenCV's reflected edge


def test_an_ego_window_turns_and_moves_with_the_car():
    """The whole scene turned and shifted about the car: the same ego image, buildings aside."""
    ego = HistoryRaster(load_scenario("cross-10"), HistoryLayout.ego())
    cars, peds, path = _random_history(np.random.default_rng(4))
    turn, shift = 0.7, np.array([3.0, -2.0])
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])

    def move(xy):
        with np.errstate(invalid="ignore"):  # absent pedestrians stay non-finite
            return (xy - cars[0, :2]) @ rot.T + cars[0, :2] + shift

    moved = cars.copy()
    moved[:, :2], moved[:, 2] = move(cars[:, :2]), cars[:, 2] + turn
    a, b = ego.image(cars, peds, path), ego.image(moved, move(peds), move(path))
    assert np.allclose(a[4:], b[4:], atol=1e-6)  # path and car channels
    assert not np.allclose(ego.statics(ego.frames(cars[None])), ego.statics(ego.frames(moved[None])))


def test_layouts_name_their_anchor_and_old_records_are_world_anchored():
    with pytest.raises(ValueError, match="anchor 'car'"):
        HistoryLayout(anchor="car")
    record = {"frames": 4, "size": 32, "levels": 5, "extent": 40.0, "centre": [0.0, 0.0], "frame_dt": 0.3,
              "channels": 9}
    assert HistoryLayout.from_record(record) == HistoryLayout()
    assert HistoryLayout.from_record({**record, "anchor": "ego", "centre": [0.0, 10.0]}) == HistoryLayout.ego()
