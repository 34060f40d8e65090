"""The networks' architectures and how their heads become the search's prior."""
import numpy as np
import pytest
import torch

from letsdrive_plugin.driving.actions import N_JOINT, N_STEER
from letsdrive_plugin.nets.architectures import ARCHS, IN_CHANNELS, count_macs, make_net
from letsdrive_plugin.nets.heads import (
    STEER_BINS,
    joint_prior,
    steer_bins,
    steering_values,
)


@pytest.mark.parametrize("arch", ["tiny", "gppn-tiny", "trunk"])
def test_every_architecture_maps_history_images_to_the_three_heads(arch):
    net = make_net(arch).eval()
    with torch.no_grad():
        steer, accel, value = net(torch.rand(5, IN_CHANNELS, 32, 32), torch.rand(5))
    assert steer.shape == (5, STEER_BINS) and accel.shape == (5, 3) and value.shape == (5,)
    assert torch.isfinite(steer).all() and torch.isfinite(value).all()


def test_multiply_adds_grow_with_the_architecture():
    macs = {a: count_macs(make_net(a)) for a in ("tiny", "gppn-tiny", "authors")}
    assert 2e6 < macs["tiny"] < 3e6  # 5x5/2 9->16, 3x3/2 16->32, one block at 8 x 8, three heads
    assert macs["tiny"] < macs["gppn-tiny"] < macs["authors"] and macs["authors"] > 100e6
    with pytest.raises(ValueError, match="unknown architecture"):
        make_net("resnet-50")
    assert set(ARCHS) >= {"tiny", "authors"}


def test_the_prior_is_a_distribution_over_the_joint_actions_that_follows_the_heads():
    rng = np.random.default_rng(0)
    prior = joint_prior(rng.normal(size=(4, STEER_BINS)), rng.normal(size=(4, 3)))
    assert prior.shape == (4, N_JOINT) and np.allclose(prior.sum(1), 1.0) and np.all(prior > 0)
    # A sure steering bin k lands on the joint steering values at its two edges, k and k + 1.
    for k in (0, 6, STEER_BINS - 1):
        logits = np.full((1, STEER_BINS), -50.0)
        logits[0, k] = 50.0
        values = steering_values(np.exp(logits) / np.exp(logits).sum())
        assert values.shape == (1, N_STEER) and set(np.argsort(values[0])[-2:]) == {k, k + 1}
        accel = np.array([[-50.0, 50.0, -50.0]])  # sure: Accelerate (id 1)
        best = int(np.argmax(joint_prior(logits, accel)))
        assert best % 3 == 1 and best // 3 in (k, k + 1)
    # The label of an angle and the prior's steering values agree: bin k spans values k and k + 1.
    angles = np.radians(np.arange(-35, 35, 5) + 2.5)  # bin centres
    assert list(steer_bins(angles, np.radians(35))) == list(range(STEER_BINS))


def test_the_speed_input_reaches_every_head_and_images_only_nets_ignore_it():
    torch.manual_seed(0)
    images = torch.rand(2, IN_CHANNELS, 32, 32).repeat(2, 1, 1, 1)
    speed = torch.tensor([0.0, 0.0, 1.5, 1.5])
    with torch.no_grad():
        moving = make_net("tiny").eval()(images, speed)
        still = make_net("tiny-images").eval()(images, speed)
    for head in moving:
        assert not torch.allclose(head[:2], head[2:])  # same images, another speed: other outputs
    for head in still:
        assert torch.equal(head[:2], head[2:])
    with pytest.raises(ValueError, match="speed"):
        make_net("tiny")(images)
