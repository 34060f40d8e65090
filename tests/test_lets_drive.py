"""LeTS-Drive: training on the committed sample, checkpoints, and the nets inside the search."""
import json
import math

import numpy as np
import pytest
import torch

from letsdrive_plugin.features.raster import HistoryLayout
from letsdrive_plugin.nets.architectures import make_net
from letsdrive_plugin.nets.checkpoint import (
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)
from letsdrive_plugin.nets.runtime import file_sha256, load_runner
from letsdrive_plugin.planners import Observation, Task, make_planner
from letsdrive_plugin.sim.drive import DriveConfig, run_drive
from sumo_scenarios import UserError, load_scenario
from training.train import train

DATA = "tests/data/expert-sample"


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    out = tmp_path_factory.mktemp("ckpt")
    result = train(DATA, out, "tiny", epochs=3, progress=False)
    return out, result


def test_training_lowers_the_loss_and_resumes(checkpoint, tmp_path):
    out, result = checkpoint
    lines = (out / "metrics.csv").read_text().splitlines()
    rows = [dict(zip(lines[0].split(","), map(float, r.split(",")))) for r in lines[1:]]
    assert len(rows) == 3 and rows[-1]["train_loss"] < rows[0]["train_loss"]
    assert (out / "curves.png").stat().st_size > 1000
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["dataset"]["hash"] == result["dataset"]["hash"] and manifest["layout"]["channels"] == 9
    # Killed after two epochs and rerun: the same third epoch as the uninterrupted run.
    train(DATA, tmp_path, "tiny", epochs=2, progress=False)
    again = train(DATA, tmp_path, "tiny", epochs=3, progress=False)
    assert again["epochs_run"] == 3 and again["best"]["val_loss"] == pytest.approx(result["best"]["val_loss"], abs=1e-6)


def test_score_rebuilds_the_validation_split_and_splits_it_by_speed(checkpoint):
    """On its own dataset a checkpoint is scored on its validation drives (training's own
    numbers come back); on another it is scored on every drive; the collision drive apart."""
    from training.score import score

    out, result = checkpoint
    own = score(DATA, str(out))
    assert own["held_out"] == "validation drives" and own["all"]["samples"] == result["dataset"]["val_samples"]
    assert own["all"]["steer_top1"] == pytest.approx(result["best"]["val_steer_acc"], abs=1e-6)
    assert own["all"]["value_mae"] == pytest.approx(result["best"]["val_value_mae"], rel=1e-4)
    assert own["collision_drives"]["samples"] == 20 and own["collision_drives"]["value_label_mean"] < -100
    shipped = score(DATA)
    assert shipped["held_out"] == "every drive (another dataset)"
    assert shipped["all"]["samples"] == result["dataset"]["samples"]
    assert sum(b["samples"] for b in shipped["speed_bands_m_s"].values()) == shipped["all"]["samples"]
    assert shipped["off_path"]["samples"] < shipped["all"]["samples"]  # the expert keeps to its path


def test_path_offsets_are_the_cars_distance_from_its_own_path():
    from training.score import path_offsets

    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 5.0], [0.0, 6.0]])
    car = np.zeros((2, 4, 3))
    car[0, 0, :2], car[1, 0, :2] = (1.0, 0.7), (3.0, 5.0)  # beside its path; past the end of its own
    offsets = path_offsets({"car_hist": car, "path": path, "path_offsets": np.array([0, 3, 5])})
    assert offsets == pytest.approx([0.7, 3.0])


def test_training_can_start_from_a_checkpoints_weights(checkpoint, tmp_path):
    """--init: the run starts from the checkpoint (its weights, not fresh ones, at a learning
    rate too small to move them), records it, and refuses another architecture or a resume
    from other weights."""
    out, _ = checkpoint
    train(DATA, tmp_path / "tuned", "tiny", epochs=1, lr=1e-12, progress=False, init=out)
    start = torch.load(out / "model.pt", weights_only=True)
    tuned = torch.load(tmp_path / "tuned" / "model.pt", weights_only=True)
    fresh = make_net("tiny").state_dict()
    weights = [k for k in start if k.endswith("weight") and start[k].dim() > 1]
    assert weights and all(torch.allclose(tuned[k], start[k], atol=1e-8) for k in weights)
    assert not all(torch.allclose(fresh[k], start[k], atol=1e-3) for k in weights)
    manifest = json.loads((tmp_path / "tuned" / "manifest.json").read_text())
    assert manifest["training"]["init"] == {"path": str(out), "model_pt": file_sha256(out / "model.pt")}
    with pytest.raises(UserError, match="is a tiny net, not --arch tiny-images"):
        train(DATA, tmp_path / "other", "tiny-images", epochs=1, progress=False, init=out)
    with pytest.raises(UserError, match="another architecture, dataset or loss"):
        train(DATA, tmp_path / "tuned", "tiny", epochs=2, progress=False)


def test_value_only_drives_train_the_value_head_alone(tmp_path):
    """--value-data: those drives' steering and acceleration are no labels (changing them
    changes no loss), their returns are; the manifest counts the imitation samples."""
    from training.train import _losses

    net, torch_rng = make_net("tiny"), torch.Generator().manual_seed(0)
    x, speed = torch.rand(6, 9, 32, 32, generator=torch_rng), torch.rand(6, generator=torch_rng)
    steer, accel, value = torch.tensor([0, 3, 5, 7, 9, 13]), torch.tensor([0, 1, 2, 0, 1, 2]), torch.rand(6)
    imitate = torch.tensor([True, True, True, False, False, False])
    weights = torch.tensor([0.5, 1.0, 2.0])
    for w in (None, weights):
        base, _ = _losses(net, x, speed, steer, accel, value, imitate, torch, w)
        other, _ = _losses(net, x, speed, torch.where(imitate, steer, 13 - steer), torch.where(imitate, accel, 2 - accel),
                           value, imitate, torch, w)
        moved, _ = _losses(net, x, speed, steer, accel, value + imitate.logical_not().float(), imitate, torch, w)
        base, other, moved = (float(loss.detach()) for loss in (base, other, moved))
        assert base == pytest.approx(other) and moved > base
    result = train(DATA, tmp_path, "tiny", epochs=1, progress=False, value_data=[DATA])
    assert result["dataset"]["imitation_samples"] * 2 == result["dataset"]["samples"]
    assert result["dataset"]["value_only"] == [DATA]
    with pytest.raises(UserError, match="another architecture, dataset or loss"):
        train([DATA, DATA], tmp_path, "tiny", epochs=2, progress=False)


def test_balanced_acceleration_loss_is_recorded_and_not_mixed_on_resume(tmp_path):
    result = train(DATA, tmp_path, "tiny", epochs=1, progress=False, balance_accel=True)
    assert json.loads((tmp_path / "manifest.json").read_text())["training"]["balance_accel"] is True
    assert result["training"]["balance_accel"] is True
    with pytest.raises(UserError, match="another architecture, dataset or loss"):
        train(DATA, tmp_path, "tiny", epochs=2, progress=False)


def test_a_checkpoint_round_trips_and_bad_ones_are_one_clear_error(checkpoint, tmp_path):
    out, _ = checkpoint
    net, manifest = load_checkpoint(out)
    trained, _ = load_checkpoint(out)
    x, v = torch.rand(3, 9, 32, 32), torch.rand(3)
    with torch.no_grad():
        assert all(torch.equal(a, b) for a, b in zip(net(x, v), trained(x, v)))
    with pytest.raises(CheckpointError, match="trained on other images.*frames=4.*frames=3"):
        load_checkpoint(out, HistoryLayout(frames=3))
    with pytest.raises(CheckpointError, match="no manifest.json"):
        load_checkpoint(tmp_path)
    bad = tmp_path / "corrupt"
    save_checkpoint(make_net("tiny"), bad)
    (bad / "model.pt").write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="model.pt"):
        load_checkpoint(bad)
    other = tmp_path / "other"
    save_checkpoint(make_net("trunk"), other)
    m = json.loads((other / "manifest.json").read_text())
    m["config"] = json.loads((out / "manifest.json").read_text())["config"]
    (other / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="does not load into its manifest's architecture"):
        load_checkpoint(other)
    assert issubclass(CheckpointError, UserError)


def test_onnx_runtime_serves_the_torch_net(checkpoint, tmp_path):
    out, _ = checkpoint
    net, manifest = load_checkpoint(out)
    runner, _ = load_runner(out)
    x = np.random.default_rng(0).random((5, 9, 32, 32), np.float32)
    v = np.linspace(0.0, 1.5, 5, dtype=np.float32)
    with torch.no_grad():
        want = [t.numpy() for t in net(torch.from_numpy(x), torch.from_numpy(v))]
    for got, ref in zip(runner(x, v), want):
        assert got.shape == ref.shape and np.allclose(got, ref, atol=1e-4)
    # A model.pt replaced after its export: the stale model.onnx is not used, model.pt is exported again.
    stale = tmp_path / "stale"
    save_checkpoint(make_net("tiny"), stale)
    (stale / "model.pt").write_bytes((out / "model.pt").read_bytes())
    assert np.allclose(load_runner(stale)[0](x, v)[0], want[0], atol=1e-4)
    manifest = json.loads((stale / "manifest.json").read_text())
    manifest["onnx_of"] = file_sha256(stale / "model.pt")
    (stale / "model.onnx").write_bytes(b"not onnx")
    (stale / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(CheckpointError, match="model.onnx is corrupt"):
        load_runner(stale)


SC = load_scenario("cross-10")


def _task():
    from letsdrive_plugin.physics.vehicle import VehicleParams

    return Task(SC, VehicleParams(), SC.ego_goals[2].copy(), SC.ego_goal_node(2), 7)


def _obs(t=0.0):
    x, y, yaw = SC.ego_starts[0]
    peds = np.random.default_rng(3).uniform((-15, -15), (5, 15), (25, 2))  # none within 8 m of the car
    return Observation(t, np.array([x, y, yaw, 1.0]), peds, np.zeros_like(peds), SC.ego_goals[2].copy())


def test_the_lazy_guided_search_calls_the_nets_once_per_action_it_takes(checkpoint):
    out, _ = checkpoint
    # (value=False: an undertrained value net may exceed the upper bound and close the root's gap.)
    planner = make_planner("lets-drive", checkpoint=str(out), trials=15, value=False)
    planner.reset(_task())
    seen, opened = [], []
    run = planner.nets.net
    planner.nets.net = lambda x, v: seen.append(len(x)) or run(x, v)
    bound = planner.solver._open
    planner.solver._open = lambda q: opened.append(q) or bound(q)
    planner.act(_obs())
    tree = planner.solver.tree
    children = [int(tree.qi[q, 2] - tree.qi[q, 1]) for q in opened]  # Q_END - Q_FIRST
    assert len(opened) >= 2 and planner.nets.calls == len(seen) == len(opened) + 1  # the root, then one each
    assert seen == [1] + children  # one batch: the taken action's observation branches


def test_a_batch_of_node_images_is_each_node_drawn_alone(checkpoint):
    """The batched history gathering (shared ancestors) gives every node the image of its own
    first scenario walked up through its ancestors, then the real history."""
    out, _ = checkpoint
    planner = make_planner("lets-drive", checkpoint=str(out), trials=15, value=False)
    planner.reset(_task())
    for t in range(3):
        planner.act(_obs(t / 3))
    from letsdrive_plugin.despot.tree import BeliefNode
    from letsdrive_plugin.driving.layout import CAR_PATH_INDEX, CAR_V, state_history

    tree, nets = planner.solver.tree, planner.nets
    deep = [i for i in range(tree.n_beliefs) if tree.bi[i, 0] >= 2 and tree.bf[i, 0] > -np.inf][:6]
    nodes = [BeliefNode(tree, 0)] + [BeliefNode(tree, i) for i in deep]
    assert len(nodes) > 3
    batch, states = nets.images(nodes)
    assert np.array_equal(states[:, CAR_V], [node.states[0, CAR_V] for node in nodes])  # each node's first scenario
    for node, image in zip(nodes, batch):
        s, rows, b = node.scenarios[0], [], node
        while b is not None and len(rows) < 4:
            rows.append(b.states[list(b.scenarios).index(s)])
            b = b.parent.parent if b.parent is not None else None
        cars, peds = state_history(np.array(rows), 20)
        k = len(rows)
        older = np.minimum(np.arange(1, 4 - k + 1), len(nets.cars) - 1)
        car_hist = np.concatenate([cars, nets.cars[older]])
        ped_hist = np.full((4, max(20, nets.peds.shape[1]), 2), np.inf)
        ped_hist[:k, :20], ped_hist[k:, :nets.peds.shape[1]] = peds, nets.peds[older]
        alone = nets.raster.image(car_hist, ped_hist, nets.path[int(rows[0][CAR_PATH_INDEX]):])
        assert np.array_equal(image, alone)


def test_value_net_output_lands_in_the_new_nodes_lower_bounds(checkpoint):
    """(Under the trivial upper bound: the three-epoch net's value may exceed the goal bound, and
    such a value is overruled by the rollout, ``test_despot``.)"""
    out, _ = checkpoint
    planner = make_planner("lets-drive", checkpoint=str(out), trials=3, prior=False, upper_bound="zero", value_depth=0)
    planner.reset(_task())
    planner.act(_obs())
    from letsdrive_plugin.despot.tree import BeliefNode

    root = BeliefNode(planner.solver.tree, 0)
    value = _net_value(planner, [root])
    assert root.weight == pytest.approx(1.0) and root.default_value == pytest.approx(value, rel=1e-5)


def _net_value(planner, nodes) -> float:
    """The first node's learned value as the search books it: the value head x 10, plus the
    detour its car's pose adds to progress along the path."""
    from letsdrive_plugin.driving.layout import CAR_V

    images, states = planner.nets.images(nodes)
    return float(planner.nets.net(images, states[:, CAR_V])[2][0]) * 10.0 + float(planner.model.detour(states)[0])


def test_value_depth_leaves_the_shallower_nodes_to_rollouts(checkpoint):
    """With ``value_depth=2`` the root and the depth-1 nodes take the default policy's
    rollouts (as the prior-only planner's root does), deeper ones the net's value (under the
    trivial upper bound, which never overrules it)."""
    out, _ = checkpoint
    from letsdrive_plugin.despot.tree import BeliefNode

    def search(**options):
        planner = make_planner("lets-drive", checkpoint=str(out), trials=6, upper_bound="zero", **options)
        planner.reset(_task())
        planner.act(_obs())
        return planner, planner.solver.tree

    _, rolled = search(value=False)
    gated, tree = search(value_depth=2)
    root = BeliefNode(tree, 0)
    net_root = _net_value(gated, [root])
    assert root.default_value == BeliefNode(rolled, 0).default_value != pytest.approx(net_root, rel=1e-5)
    deep = [BeliefNode(tree, i) for i in range(tree.n_beliefs) if tree.bi[i, 0] == 2 and tree.bf[i, 0] > -np.inf][:1]
    assert deep  # a bounded depth-2 node took the net's value (x 10, times its weight) as its default value
    value = _net_value(gated, deep)
    assert deep[0].default_value == pytest.approx(value * deep[0].weight, rel=1e-5)
    with pytest.raises(UserError, match="value_depth"):
        make_planner("lets-drive", checkpoint=str(out), value_depth=-1)


def _off_path(nets, state):
    from letsdrive_plugin.driving.layout import CAR_PATH_INDEX, CAR_X, CAR_Y

    near = nets.path[int(state[CAR_PATH_INDEX])]
    return np.hypot(state[CAR_X] - near[0], state[CAR_Y] - near[1]) > 0.05


def _slower(nets, state):
    from letsdrive_plugin.driving.layout import CAR_V

    return state[CAR_V] < 1.5  # the car starts at 1 m/s: the tree's accelerations reach 1.5


@pytest.mark.parametrize("option, limit, unvalued", [("value_off_path", 0.05, _off_path),
                                                     ("value_min_speed", 1.5, _slower)])
def test_nodes_the_value_net_never_saw_are_left_to_rollouts(checkpoint, option, limit, unvalued):
    """A node whose car is more than ``value_off_path`` m from its path point, or slower than
    ``value_min_speed`` (states the value net's labels never were, or were only the expert's
    short waits), takes the default policy's rollout; the others take the net's value."""
    out, _ = checkpoint
    from letsdrive_plugin.despot.tree import BeliefNode

    planner = make_planner("lets-drive", checkpoint=str(out), trials=12, upper_bound="zero", value_depth=0,
                           **{option: limit})
    planner.reset(_task())
    planner.act(_obs())
    tree, nets = planner.solver.tree, planner.nets
    bounded = [BeliefNode(tree, i) for i in range(tree.n_beliefs) if tree.bf[i, 0] > -np.inf]
    left = []
    for b in bounded:
        left.append(unvalued(nets, nets.images([b])[1][0]))
        learned = _net_value(planner, [b]) * b.weight
        assert (b.default_value != pytest.approx(learned, rel=1e-5)) if left[-1] else \
            (b.default_value == pytest.approx(learned, rel=1e-5))
    assert 0 < sum(left) == planner.stats()["unvalued"] < len(bounded)
    with pytest.raises(UserError, match=option):
        make_planner("lets-drive", checkpoint=str(out), **{option: -1.0})


def test_a_one_hot_prior_leads_the_first_trials(checkpoint):
    out, _ = checkpoint
    planner = make_planner("lets-drive", checkpoint=str(out), trials=4, value=False)
    planner.reset(_task())
    favourite = 7 * 3 + 1  # straight on, accelerate
    one_hot = np.full(45, 1e-6)
    one_hot[favourite] = 1.0
    planner.nets.prior = lambda nodes: np.tile(one_hot / one_hot.sum(), (len(nodes), 1))
    planner.act(_obs())
    root = planner.solver.tree
    from letsdrive_plugin.despot.tree import BeliefNode

    visits = [q.visits for q in BeliefNode(root, 0).children]
    assert int(np.argmax(visits)) == favourite


def test_lets_drive_with_a_trial_budget_replays_bit_for_bit(checkpoint):
    out, _ = checkpoint
    rows = [run_drive(DriveConfig(map="cross-16", planner="lets-drive", seed=52, mirror="none", max_time=6.0),
                      make_planner("lets-drive", checkpoint=str(out), trials=5)).row() for _ in range(2)]
    for r in rows:
        r.pop("decision_ms_mean"), r.pop("decision_ms_p95")
    assert rows[0] == rows[1] and rows[0]["decisions"] > 10


def test_imitation_drives_with_the_policy_net(checkpoint):
    out, _ = checkpoint
    result = run_drive(DriveConfig(map="cross-16", planner="lets-drive-imitation", seed=52, mirror="none", max_time=4.0),
                       make_planner("lets-drive-imitation", checkpoint=str(out)))
    assert result.decisions >= 10 and result.time == pytest.approx(4.0) or result.outcome != "timeout"
    assert math.isfinite(result.path_length)


def test_augmentation_turns_images_by_the_squares_symmetries_and_mirrors_the_steering():
    from training.train import symmetric

    images = torch.rand(64, 9, 32, 32)
    steer = torch.randint(0, 14, (64,))
    out, classes = symmetric(images, steer, torch.Generator().manual_seed(0), torch)
    seen = set()
    for x, y, s, c in zip(images, out, steer, classes):
        turns = [g for g in range(8) if torch.equal(
            torch.flip(torch.rot90(x, g % 4, dims=(1, 2)), dims=(2,)) if g >= 4 else torch.rot90(x, g, dims=(1, 2)), y)]
        assert len(turns) == 1
        seen.add(turns[0])
        assert int(c) == (13 - int(s) if turns[0] >= 4 else int(s))
    assert seen == set(range(8))


def test_training_with_augmentation_is_recorded_and_not_mixed_on_resume(tmp_path):
    train(DATA, tmp_path, "tiny", epochs=1, progress=False, augment=True)
    assert json.loads((tmp_path / "manifest.json").read_text())["training"]["augment"] is True
    with pytest.raises(UserError, match="another architecture, dataset or loss"):
        train(DATA, tmp_path, "tiny", epochs=2, progress=False)


def test_an_ego_anchored_net_trains_on_redrawn_images_and_planners_draw_them(tmp_path):
    """``anchor="ego"``: the samples' images drawn again car-anchored (what the planner's raster
    draws for that history), the manifest says so, the planners take the checkpoint's layout,
    and a planner of world images refuses it."""
    from letsdrive_plugin.features.raster import HistoryRaster
    from training.dataset import dataset_layout, images_in, load_samples

    samples = load_samples(DATA)
    drawn = dataset_layout(DATA)
    ego = HistoryLayout.ego()
    images = images_in(samples, drawn, ego)
    i = len(images) // 2
    raster = HistoryRaster(load_scenario(str(samples["map"][i])), ego)
    path = samples["path"][samples["path_offsets"][i]:samples["path_offsets"][i + 1]]
    want = raster.image(samples["car_hist"][i], samples["ped_hist"][i], path)
    assert np.allclose(images[i], want, atol=1e-3) and not np.allclose(images[i], samples["images"][i], atol=1e-2)
    assert images_in(samples, drawn, drawn) is samples["images"]
    with pytest.raises(UserError, match="only their anchor"):
        images_in(samples, drawn, HistoryLayout.ego(frames=3))
    train(DATA, tmp_path, "tiny", epochs=1, progress=False, augment=True, anchor="ego")
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["layout"]["anchor"] == "ego" and manifest["training"]["anchor"] == "ego"
    assert make_planner("lets-drive", checkpoint=str(tmp_path)).layout == ego
    assert make_planner("lets-drive-imitation", checkpoint=str(tmp_path)).layout == ego
    with pytest.raises(CheckpointError, match="trained on other images.*anchor='ego'"):
        load_runner(tmp_path, HistoryLayout())
    with pytest.raises(UserError, match="another architecture, dataset or loss"):
        train(DATA, tmp_path, "tiny", epochs=2, progress=False, augment=True)


def test_ego_augmentation_only_mirrors():
    from training.train import symmetric

    images, steer = torch.rand(64, 9, 32, 32), torch.randint(0, 14, (64,))
    out, classes = symmetric(images, steer, torch.Generator().manual_seed(0), torch, turns=False)
    mirrored = torch.tensor([torch.equal(torch.flip(x, dims=(2,)), y) for x, y in zip(images, out)])
    kept = torch.tensor([torch.equal(x, y) for x, y in zip(images, out)])
    assert bool((mirrored ^ kept).all()) and 0 < int(mirrored.sum()) < 64
    assert torch.equal(classes[mirrored], 13 - steer[mirrored]) and torch.equal(classes[kept], steer[kept])


def test_near_the_goal_a_joint_planner_takes_only_the_searchs_acceleration():
    """``goal_follow``: within that many metres of the goal the steering is the path's pure
    pursuit and the acceleration the search's (the RSS code's LeTS-Drive: 10 m; default off)."""
    assert make_planner("joint-pomdp").config.goal_follow == 0.0
    commands = {}
    for follow in (0.0, 1e3):
        planner = make_planner("joint-pomdp", trials=5, goal_follow=follow)
        planner.reset(_task())
        commands[follow] = planner.act(_obs())
    along = planner._path_steer(_obs().car, planner.intended.path, planner.intended.index)
    assert commands[1e3].steer == along and commands[1e3].accel == commands[0.0].accel
    for bad in ("near", -1.0):
        with pytest.raises(UserError, match="goal_follow must be a distance"):
            make_planner("joint-pomdp", goal_follow=bad)
