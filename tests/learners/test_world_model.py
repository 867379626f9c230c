"""The LIM world model learns recorded office sequences and predicts them (paper §3.3)."""

from __future__ import annotations

import copy
import io

import gymnasium as gym
import numpy as np
import pytest
import torch

import lirl  # noqa: F401
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_world_model import IMAGINED, MapLidarDecoder, WorldModel
from lirl.learners.random_steps import record_random_steps
from lirl.learners.replay import ReplayBuffer, SequenceBatch, SequenceSampler
from tests.learning_fixtures import MAP_SPACE

CPU = torch.device("cpu")
SMALL = LIMConfig(
    latent_dim=16, hidden_dim=64, feature_dim=64, decoder_channels=8, sequence_batch=8,
)  # fmt: skip


@pytest.fixture(scope="module")
def office() -> tuple[ReplayBuffer, ReplayBuffer, gym.Space]:
    """Random-action office steps: 600 to train on, 200 held out (another seed, another map)."""
    env = gym.make("lirl/Office-v0")
    return (
        record_random_steps(env, 600, seed=0),
        record_random_steps(env, 200, seed=1),
        env.observation_space,
    )


def train(model: WorldModel, buffer: ReplayBuffer, updates: int, seed: int = 0) -> None:
    sampler = SequenceSampler(np.random.default_rng(seed))
    cfg = model.config
    for _ in range(updates):
        model.train_step(sampler.sample(buffer, cfg.sequence_batch, cfg.sequence_length, CPU))


def held_out(buffer: ReplayBuffer, n: int = 64) -> SequenceBatch:
    return SequenceSampler(np.random.default_rng(99)).sample(buffer, n, 5, CPU)


@pytest.fixture(scope="module")
def trained(office) -> tuple[WorldModel, float]:  # type: ignore[no-untyped-def]
    """A small model after 120 updates, and its untrained held-out −ELBO."""
    train_buf, test_buf, space = office
    torch.set_num_threads(1)  # module fixtures run before the autouse one of conftest
    torch.manual_seed(0)
    model = WorldModel(space, 2, SMALL)
    with torch.no_grad():
        before = model.losses(held_out(test_buf))[1]["wm/neg_elbo"].item()
    train(model, train_buf, 120)
    return model, before


def test_negative_elbo_falls_on_held_out_office_sequences(office, trained) -> None:  # type: ignore[no-untyped-def]
    model, before = trained
    with torch.no_grad():
        after = model.losses(held_out(office[1]))[1]
    assert after["wm/neg_elbo"].item() < 0.6 * before, (before, after)
    assert after["wm/kl"].item() > 0.1  # the latent carries information, not collapsed


def test_five_step_prediction_beats_repeating_the_last_frame(office, trained) -> None:  # type: ignore[no-untyped-def]
    """On held-out windows, after 120 small updates (3 seeds: 0.042 against 0.052). The
    longer run of benchmarks/world_model_figures.py also wins at one step (docs/benchmarks.md)."""
    model, _ = trained
    seq = held_out(office[1])
    assert isinstance(seq.obs, dict)
    predicted = model.predict({k: v[:, 0] for k, v in seq.obs.items()}, seq.action)
    real = seq.obs["maps"][:, 5].float() / 255
    model_error = (predicted[4]["maps"] - real).pow(2).mean().item()
    repeat_error = (seq.obs["maps"][:, 0].float() / 255 - real).pow(2).mean().item()
    assert model_error < repeat_error, (model_error, repeat_error)


def test_imagined_rollouts_chain_decoded_observations_in_the_buffer_format() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    obs = {
        "maps": torch.randint(0, 256, (3, 12, 16, 16), dtype=torch.uint8),
        "lidar": torch.rand(3, 8),
    }
    batch = model.imagine(obs, lambda o: torch.zeros(len(o["lidar"]), 2), horizon=5)
    assert isinstance(batch.obs, dict) and isinstance(batch.next_obs, dict)
    assert len(batch) <= 15 and batch.obs["maps"].dtype == torch.uint8
    assert np.all(batch.env_index == IMAGINED) and np.all(batch.slot == IMAGINED)
    if len(batch) == 15:  # no predicted termination: step k+1 starts where step k ended
        assert torch.equal(batch.obs["maps"][:3], obs["maps"])
        assert torch.equal(batch.obs["maps"][3:], batch.next_obs["maps"][:-3])
    assert torch.isfinite(batch.reward).all()


def test_a_predicted_termination_restarts_the_row_from_a_fresh_start() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    with torch.no_grad():
        model.nets.termination[-1].bias.fill_(50.0)  # every step predicted terminal
    fresh = {"maps": torch.full((4, 12, 16, 16), 7, dtype=torch.uint8), "lidar": torch.zeros(4, 8)}
    asked: list[int] = []

    def restart(count: int) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        asked.append(count)
        return {k: v[:count] for k, v in fresh.items()}, torch.zeros(count, SMALL.latent_dim)

    obs = {"maps": torch.zeros(3, 12, 16, 16, dtype=torch.uint8), "lidar": torch.zeros(3, 8)}
    policy = lambda o: torch.zeros(len(o["lidar"]), 2)  # noqa: E731
    batch = model.imagine(obs, policy, horizon=5, restart=restart)
    assert len(batch) == 15 and torch.all(batch.terminated == 1)
    assert asked == [3, 3, 3, 3]  # no restart after the last step
    assert isinstance(batch.obs, dict)
    assert torch.all(batch.obs["maps"][3:] == 7)  # each later step starts from a fresh o_0


def test_a_predicted_termination_ends_its_rollout() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    with torch.no_grad():
        model.nets.termination[-1].bias.fill_(50.0)  # every step predicted terminal
    obs = {"maps": torch.zeros(4, 12, 16, 16, dtype=torch.uint8), "lidar": torch.zeros(4, 8)}
    batch = model.imagine(obs, lambda o: torch.zeros(len(o["lidar"]), 2), horizon=5)
    assert len(batch) == 4 and torch.all(batch.terminated == 1)


def test_uncertainty_is_one_positive_scalar_per_observation() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    obs = {"maps": torch.zeros(5, 12, 16, 16, dtype=torch.uint8), "lidar": torch.zeros(5, 8)}
    u = model.uncertainty(obs)
    assert u.shape == (5,) and torch.all(u >= SMALL.min_std**2)


def test_state_dict_round_trip_resumes_training_exactly(office) -> None:  # type: ignore[no-untyped-def]
    train_buf, _, space = office
    a = WorldModel(space, 2, SMALL)
    train(a, train_buf, 3)
    saved = io.BytesIO()  # through bytes, as a checkpoint does: b shares no tensor with a
    torch.save(a.state_dict(), saved)
    saved.seek(0)
    b = WorldModel(space, 2, SMALL)
    b.load_state_dict(torch.load(saved, weights_only=True))
    seq = held_out(train_buf, 8)
    torch.manual_seed(5)
    a.train_step(seq)
    torch.manual_seed(5)
    b.train_step(seq)
    for (name, pa), pb in zip(
        a.nets.state_dict().items(), b.nets.state_dict().values(), strict=True
    ):
        assert torch.equal(pa, pb), name
    assert a.updates == b.updates == 4


def test_bad_settings_and_spaces_are_refused_with_a_named_error() -> None:
    with pytest.raises(ValueError, match="lim.imagined_share"):
        LIMConfig(imagined_share=1.0)
    with pytest.raises(ValueError, match="lim.horizon"):
        LIMConfig(horizon=0)
    for every in (0, 1.5, True):
        with pytest.raises(ValueError, match="lim.train_every must be a positive integer"):
            LIMConfig(train_every=every)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="Dict observation space"):
        WorldModel(gym.spaces.Box(-1, 1, (3,)), 1)


def test_the_channels_last_decoder_computes_the_plain_layouts_maps() -> None:
    torch.manual_seed(0)
    decoder = MapLidarDecoder(4, (12, 16, 16), 8, channels=4)
    z = torch.randn(5, 4)
    maps = decoder(z)["maps"]
    assert maps.is_contiguous(memory_format=torch.channels_last)  # what the encoders read
    plain = copy.deepcopy(decoder.deconv).to(memory_format=torch.contiguous_format)
    x = torch.relu(decoder.project(z)).view(-1, *decoder.start).contiguous()
    assert torch.allclose(maps, plain(x), atol=1e-5)
