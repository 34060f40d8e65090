"""The networks' architectures, by name (:data:`ARCHS`), one module for planners and training.

Every net maps the (B, 9, 32, 32) history images of :mod:`letsdrive_plugin.features.raster`
(and, for nets with ``speed_input``, the car's speed (B,) in m/s) to three heads: steering
logits (B, 14), acceleration logits (B, 3) and the value (B,) in units of
:data:`~.heads.VALUE_SCALE`.  The authors' RSS net (``authors-code-facts.md`` §3.2) runs a
GPPN over the pedestrian/map and path channels (0-4), concatenates its 14 output maps with the
four car channels (5-8), and feeds a residual trunk; each head is a 1x1 conv to 4 maps, ReLU,
and a linear layer.  Sizes here are chosen for one CPU core inside a search; ``authors`` keeps
their full size (GPPN l_h 50, k 5, f 7; width-32 trunk) for machines with a GPU.

The speed input is the authors' later (TRO) "semantic" input, not the RSS paper's: at 1.25 m
per pixel the images cannot show a car at <= 1.5 m/s move (a second of driving is about a
pixel), so a net without it cannot tell a car that waits from one that drives on, and in the
tree, where an Accelerate from a standstill moves the car 7 cm, its value cannot rank them.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .heads import N_ACCEL, SPEED_SCALE, STEER_BINS

IN_CHANNELS = 9
GPPN_CHANNELS = 5  # pedestrians + map at t .. t-3, and the intended path
CAR_CHANNELS = 4


@dataclass(frozen=True)
class NetConfig:
    """gppn_hidden: the GPPN's l_h (0: no GPPN, the trunk sees all nine channels).
    gppn_iterations: k.  gppn_kernel: f.  stem: "tiny" (5x5/2 then 3x3/2 convs to 8 x 8) or
    "resnet" (7x7/2 conv to 16 x 16, the authors').  width: the trunk's channels.  blocks:
    residual blocks per trunk stage (each stage after the first halves the resolution).
    speed_input: every head also sees the car's speed / SPEED_SCALE."""

    gppn_hidden: int = 0
    gppn_iterations: int = 3
    gppn_kernel: int = 3
    stem: str = "tiny"
    width: int = 32
    blocks: tuple[int, ...] = (1,)
    speed_input: bool = False

    def __post_init__(self):
        if self.stem not in ("tiny", "resnet"):
            raise ValueError(f"NetConfig.stem must be 'tiny' or 'resnet', got {self.stem!r}")
        if self.gppn_hidden < 0 or self.gppn_iterations < 1 or self.gppn_kernel % 2 != 1 or not self.blocks:
            raise ValueError("NetConfig: gppn_hidden >= 0, gppn_iterations >= 1, an odd gppn_kernel, some blocks")


ARCHS = {
    "tiny": NetConfig(speed_input=True),
    "tiny-images": NetConfig(),  # the RSS inputs alone (the checkpoints before the speed input)
    "gppn-tiny": NetConfig(gppn_hidden=8, gppn_iterations=3, gppn_kernel=3, speed_input=True),
    "gppn-small": NetConfig(gppn_hidden=16, gppn_iterations=3, gppn_kernel=5, speed_input=True),
    "trunk": NetConfig(stem="resnet", blocks=(1, 1, 1, 2), speed_input=True),
    "authors": NetConfig(gppn_hidden=50, gppn_iterations=5, gppn_kernel=7, stem="resnet", blocks=(1, 1, 1, 2)),
}


class GPPN(nn.Module):
    """Gated path planning network (Lee et al. 2018) as the authors use it: a 3x3 conv to
    ``hidden`` maps and 3x3 convs to the LSTM's initial h and c, then ``iterations - 1``
    rounds of an f x f conv of h to one map fed, pixel by pixel, to an LSTM cell; a final 1x1
    conv to ``out`` maps."""

    def __init__(self, in_channels: int, hidden: int, iterations: int, kernel: int, out: int):
        super().__init__()
        self.iterations = iterations
        self.encode = nn.Conv2d(in_channels, hidden, 3, padding=1)
        self.h0 = nn.Conv2d(hidden, hidden, 3, padding=1)
        self.c0 = nn.Conv2d(hidden, hidden, 3, padding=1)
        self.step = nn.Conv2d(hidden, 1, kernel, padding=kernel // 2)
        self.cell = nn.LSTMCell(1, hidden)
        self.out = nn.Conv2d(hidden, out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, _, n, m = x.shape
        e = self.encode(x)
        h, c = self.h0(e), self.c0(e)
        hidden = h.shape[1]
        for _ in range(self.iterations - 1):
            r = self.step(h).permute(0, 2, 3, 1).reshape(-1, 1)
            h, c = self.cell(r, (h.permute(0, 2, 3, 1).reshape(-1, hidden), c.permute(0, 2, 3, 1).reshape(-1, hidden)))
            h = h.reshape(b, n, m, hidden).permute(0, 3, 1, 2)
            c = c.reshape(b, n, m, hidden).permute(0, 3, 1, 2)
        return self.out(h)


class BasicBlock(nn.Module):
    """Two 3x3 convs with batch norm and a skip connection (ResNet's basic block)."""

    def __init__(self, channels_in: int, channels: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(channels_in, channels, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(channels)
        self.conv2 = nn.Conv2d(channels, channels, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(channels)
        self.skip = nn.Identity() if stride == 1 and channels_in == channels else nn.Sequential(
            nn.Conv2d(channels_in, channels, 1, stride, bias=False), nn.BatchNorm2d(channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        return torch.relu(self.bn2(self.conv2(y)) + self.skip(x))


class Head(nn.Module):
    """A 1x1 conv to 4 maps, ReLU, and a linear layer (over those maps and ``extra`` more
    numbers) to ``out`` numbers."""

    def __init__(self, channels: int, cells: int, out: int, extra: int = 0):
        super().__init__()
        self.conv = nn.Conv2d(channels, 4, 1)
        self.fc = nn.Linear(4 * cells + extra, out)

    def forward(self, x: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        features = torch.relu(self.conv(x)).flatten(1)
        return self.fc(features if extra is None else torch.cat([features, extra], dim=1))


class DriveNet(nn.Module):
    """Policy and value net: images (B, 9, 32, 32) and, with ``speed_input``, the car's speed
    (B,) m/s -> (steering logits (B, 14), acceleration logits (B, 3), value (B,) in units of
    VALUE_SCALE)."""

    def __init__(self, config: NetConfig = NetConfig(), size: int = 32):
        super().__init__()
        self.config = config
        c = config
        if c.gppn_hidden:
            self.gppn = GPPN(GPPN_CHANNELS, c.gppn_hidden, c.gppn_iterations, c.gppn_kernel, STEER_BINS)
            channels = STEER_BINS + CAR_CHANNELS
        else:
            self.gppn, channels = None, IN_CHANNELS
        if c.stem == "tiny":
            self.stem = nn.Sequential(nn.Conv2d(channels, 16, 5, 2, 2), nn.ReLU(),
                                      nn.Conv2d(16, c.width, 3, 2, 1), nn.ReLU())
            side = size // 4
        else:
            self.stem = nn.Sequential(nn.Conv2d(channels, c.width, 7, 2, 3, bias=False), nn.BatchNorm2d(c.width),
                                      nn.ReLU())
            side = size // 2
        stages = []
        for i, n in enumerate(c.blocks):
            stride = 1 if i == 0 else 2
            side = (side + stride - 1) // stride
            stages += [BasicBlock(c.width, c.width, stride)] + [BasicBlock(c.width, c.width) for _ in range(n - 1)]
        self.trunk = nn.Sequential(*stages)
        cells, extra = side * side, int(c.speed_input)
        self.steer = Head(c.width, cells, STEER_BINS, extra)
        self.accel = Head(c.width, cells, N_ACCEL, extra)
        self.value = Head(c.width, cells, 1, extra)

    def forward(self, images: torch.Tensor, speed: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        if self.config.speed_input and speed is None:
            raise ValueError("this net takes the car's speed (B,) m/s beside the images")
        extra = speed[:, None] / SPEED_SCALE if self.config.speed_input else None
        x = images
        if self.gppn is not None:
            x = torch.cat([self.gppn(images[:, :GPPN_CHANNELS]), images[:, GPPN_CHANNELS:]], dim=1)
        x = self.trunk(self.stem(x))
        return self.steer(x, extra), self.accel(x, extra), self.value(x, extra)[:, 0]


def make_net(arch: str) -> DriveNet:
    """A fresh net of the named architecture (:data:`ARCHS`)."""
    if arch not in ARCHS:
        raise ValueError(f"unknown architecture {arch!r}; known: {', '.join(ARCHS)}")
    return DriveNet(ARCHS[arch])


def count_macs(net: DriveNet, size: int = 32) -> int:
    """Multiply-adds for one image, counted over the convolutions, linear layers and LSTM cells
    a forward pass runs."""
    total = 0

    def conv(m, inp, out):
        nonlocal total
        total += out.numel() // out.shape[0] * (m.in_channels // m.groups) * m.kernel_size[0] * m.kernel_size[1]

    def linear(m, inp, out):
        nonlocal total
        total += out.numel() // out.shape[0] * m.in_features

    def lstm(m, inp, out):
        nonlocal total
        total += inp[0].shape[0] * 4 * m.hidden_size * (m.input_size + m.hidden_size)

    hooks = []
    for m in net.modules():
        kind = conv if isinstance(m, nn.Conv2d) else linear if isinstance(m, nn.Linear) else \
            lstm if isinstance(m, nn.LSTMCell) else None
        if kind is not None:
            hooks.append(m.register_forward_hook(kind))
    was_training = net.training
    net.eval()
    with torch.no_grad():
        net(torch.zeros(1, IN_CHANNELS, size, size), torch.zeros(1))
    net.train(was_training)
    for h in hooks:
        h.remove()
    return total
