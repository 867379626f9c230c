"""Two layer-level choices behind LIRL's speed (issue 8, "Speed"), each against its
plain form on the same inputs, in CPU ms per call (single thread):

* the world model's decoder in channels-last (oneDNN deconvolutions) against the
  default layout: 122 rows (one imagination step of a rollout), forward, and 96
  rows (a world-model step's sequences), forward + backward;
* the map encoder's in-place ReLUs against fresh activation buffers: a no-grad pass
  over 350 rows (MSPL's window) and a forward + backward over 128 (SAC's o_t).

Each pair also checks that both forms compute the same values.

    python benchmarks/lirl_layer_choices.py --repeats 20
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Callable

import torch
from torch import nn

from lirl.learners.config import EncoderConfig
from lirl.learners.lirl.lim_world_model import MapLidarDecoder
from lirl.learners.observation_encoder import MapLidarEncoder, scale_maps


def cpu_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm-up: oneDNN builds its kernels on the first call
    start = time.process_time()
    for _ in range(repeats):
        fn()
    return 1e3 * (time.process_time() - start) / repeats


def no_grad(fn: Callable[[], object]) -> Callable[[], object]:
    def run() -> object:
        with torch.no_grad():
            return fn()

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    n = args.repeats

    decoder = MapLidarDecoder(32, (12, 32, 32), 32, channels=16)
    plain_deconv = copy.deepcopy(decoder.deconv).to(memory_format=torch.contiguous_format)
    x = torch.relu(decoder.project(torch.randn(122, 32))).view(-1, *decoder.start).detach()
    fast = x.contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        assert torch.allclose(decoder.deconv(fast), plain_deconv(x), atol=1e-5)

    encoder = MapLidarEncoder((12, 32, 32), 32, EncoderConfig())
    plain = copy.deepcopy(encoder)
    for module in plain.modules():
        if isinstance(module, nn.ReLU):
            module.inplace = False
    maps = torch.randint(0, 256, (350, 12, 32, 32), dtype=torch.uint8)
    obs = {"maps": scale_maps(maps), "lidar": torch.rand(350, 32)}
    head = {k: v[:128] for k, v in obs.items()}
    with torch.no_grad():
        assert torch.equal(encoder(obs), plain(obs))

    rows = [
        (
            "decoder, 122 rows, forward (no grad)",
            no_grad(lambda: plain_deconv(x)),
            no_grad(lambda: decoder.deconv(fast)),
        ),
        (
            "decoder, 96 rows, forward + backward",
            lambda: plain_deconv(x[:96]).sum().backward(),
            lambda: decoder.deconv(fast[:96]).sum().backward(),
        ),
        ("encoder, 350 rows, no grad", no_grad(lambda: plain(obs)), no_grad(lambda: encoder(obs))),
        (
            "encoder, 128 rows, forward + backward",
            lambda: plain(head).sum().backward(),
            lambda: encoder(head).sum().backward(),
        ),
    ]
    print(f"{'CPU ms per call':40s} {'plain':>8s} {'lirl':>8s}")
    for name, before, after in rows:
        print(f"{name:40s} {cpu_ms(before, n):8.2f} {cpu_ms(after, n):8.2f}")


if __name__ == "__main__":
    main()
