"""LIRL = SAC + MAER + LIM + MSPL: each flag removes its part, all off is SAC, resume is exact."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.cli import build_parser, main
from lirl.commands.run_options import new_config
from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.lirl.agent import LIRL
from lirl.learners.lirl.config import LIMConfig, LirlConfig
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.lirl.state_encoder import state_blocks
from lirl.learners.observation_encoder import MapLidarEncoder, scale_maps
from lirl.learners.replay import ReplayBuffer, UniformSampler
from lirl.learners.sac import SAC
from lirl.runs.config import RunConfig
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import train
from tests.learners.test_replay import obs_at
from tests.learning_fixtures import MAP_SPACE, FakeCoverageEnv
from tests.runs.test_training import tiny

SMALL = SACConfig(batch_size=16, hidden=(16,))
FAKE_ID = "lirl-test/FakeCoverage-v0"


def filled_buffer(agent: LIRL | None = None, steps: int = 60) -> ReplayBuffer:
    """Episodes of 9 steps; ``agent`` observes each step as the training loop has it do."""
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=100)
    rng = np.random.default_rng(0)
    for t in range(steps):
        done = np.array([t % 9 == 8])
        action = rng.uniform(-1, 1, (1, 2)).astype(np.float32)
        reward = rng.random(1)
        written = buffer.add(obs_at(t), action, reward, obs_at(t + 1), done, done)
        if agent is not None:
            infos = {"coverage_rate": rng.random(1), "collided": rng.random(1) < 0.1}
            agent.observe(obs_at(t), action, reward, written, infos, done)
    return buffer


def test_with_every_part_off_the_update_is_sacs() -> None:
    torch.manual_seed(0)
    sac = SAC(MAP_SPACE, 2, SMALL)
    torch.manual_seed(0)
    off = LirlConfig(maer=False, lim=False, mspl=False)
    lirl = LIRL(MAP_SPACE, 2, off, SMALL, n_envs=1, capacity=100)
    buffer = filled_buffer()
    plain = UniformSampler(np.random.default_rng(3)).sample(buffer, 16, torch.device("cpu"))
    composed = lirl.make_sampler(np.random.default_rng(3)).sample(buffer, 16, torch.device("cpu"))
    assert np.array_equal(plain.slot, composed.slot) and composed.window is None
    for _ in range(3):
        torch.manual_seed(1)
        expected = sac.update(plain)
        torch.manual_seed(1)
        assert lirl.update(composed) == expected
    for a, b in zip(sac.online.parameters(), lirl.sac.online.parameters(), strict=True):
        assert torch.equal(a, b)
    for a, b in zip(sac.actor.parameters(), lirl.sac.actor.parameters(), strict=True):
        assert torch.equal(a, b)


def small_lim() -> LIMConfig:
    sizes = {"latent_dim": 3, "hidden_dim": 16, "conv_channels": 8, "feature_dim": 16}
    return LIMConfig(**sizes, lidar_hidden=8, decoder_channels=4, start_pool=8, sequence_batch=4)


def test_the_world_model_fills_its_share_of_the_batch_and_its_latent_enters_the_state() -> None:
    model = WorldModel(MAP_SPACE, 2, small_lim())
    agent = LIRL(MAP_SPACE, 2, LirlConfig(), SMALL, n_envs=1, capacity=100, world_model=model)
    base = MapLidarEncoder((12, 16, 16), 8, EncoderConfig())
    read = LirlConfig().memory_read_dim  # the memory read's width in s_t, not the entry's
    assert read is not None
    assert agent.sac.encoder.feature_dim == base.feature_dim + read + 3 + 1
    buffer = filled_buffer(agent)
    sampler = agent.make_sampler(np.random.default_rng(0))
    for size in (16, 20, 33):
        batch = sampler.sample(buffer, size, torch.device("cpu"))
        imagined = round(0.3 * size)
        assert len(batch) == size and int((batch.env_index == -1).sum()) == imagined
        assert batch.window is not None and len(batch.window) == size - imagined
        assert batch.sequences is not None and batch.sequences.length == 5
    updates = model.updates
    metrics = agent.update(sampler.sample(buffer, 16, torch.device("cpu")))
    assert model.updates == updates + 1 and "mspl/n_mean" in metrics


@pytest.mark.parametrize(("every", "trained_at"), [(1, [0, 1, 2, 3, 4, 5, 6]), (3, [0, 3, 6])])
def test_the_world_model_trains_on_every_train_every_th_update(
    every: int, trained_at: list[int]
) -> None:
    model = WorldModel(MAP_SPACE, 2, replace(small_lim(), train_every=every))
    agent = LIRL(MAP_SPACE, 2, LirlConfig(), SMALL, n_envs=1, capacity=100, world_model=model)
    buffer = filled_buffer(agent)
    sampler = agent.make_sampler(np.random.default_rng(0))
    seen, logged = [], []
    for update in range(7):
        batch = sampler.sample(buffer, 16, torch.device("cpu"))
        before = model.updates
        metrics = agent.update(batch)
        assert (batch.sequences is not None) == (model.updates > before)
        if model.updates > before:
            seen.append(update)
        logged.append(metrics["wm/kl"])  # every update reports the latest world-model step
    assert seen == trained_at  # train_every = 1: one world-model step per update, as before
    assert len(set(logged)) == len(trained_at)


@pytest.mark.parametrize(
    ("config", "memory", "priorities", "mspl"),
    [
        (LirlConfig(lim=False), True, True, True),
        (LirlConfig(lim=False, maer=False), False, False, True),
        (LirlConfig(lim=False, mspl=False), True, True, False),
    ],
    ids=["lirl-no-lim", "no-maer", "no-mspl"],
)
def test_each_flag_removes_its_part(
    config: LirlConfig, memory: bool, priorities: bool, mspl: bool
) -> None:
    agent = LIRL(MAP_SPACE, 2, config, SMALL, n_envs=1, capacity=100)
    assert (agent.memory is not None) == memory
    assert isinstance(agent.sac.encoder, MapLidarEncoder) == (not memory)
    assert (agent.priorities is not None) == priorities
    assert (agent.mspl is not None) == mspl
    batch = agent.make_sampler(np.random.default_rng(0)).sample(
        filled_buffer(agent), 16, torch.device("cpu")
    )
    assert (batch.window is not None) == mspl
    assert ("mspl/n_mean" in agent.update(batch)) == mspl


def test_observe_gives_priorities_from_coverage_rate_and_writes_memory() -> None:
    agent = LIRL(MAP_SPACE, 2, LirlConfig(lim=False), SMALL, n_envs=2, capacity=100)
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=100, n_envs=2)
    infos = {"coverage_rate": np.array([0.5, 0.0]), "collided": np.array([False, True])}
    done = np.zeros(2, bool)
    action = np.zeros((2, 2), np.float32)
    written = buffer.add(obs_at(0, 2), action, np.ones(2), obs_at(1, 2), done, done)
    agent.observe(obs_at(0, 2), action, np.ones(2), written, infos, done)
    assert agent.priorities is not None and agent.writer is not None
    assert agent.priorities.leaves[:, 0] == pytest.approx([(0.5 + 1e-5) ** 0.6, 1e-5**0.6])
    assert np.array_equal(agent.priorities.leaves > 0, buffer.valid)
    assert agent.writer.bank.count == 2  # one efficient step, one collision


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--agent", "mb-i", "--set", "lirl.lim=false"],
            "mb-i is SAC with the imagination module only",
        ),
        (
            ["--agent", "lirl", "--set", "lirl.mspl=false", "--set", "lirl.fixed_n=2"],
            "needs MSPL on",
        ),
        (
            ["--agent", "lirl", "--set", "lirl.fixed_n=9"],
            "lirl.fixed_n (9) must be ≤ lirl.horizon (5)",
        ),
    ],
)
def test_meaningless_flag_combinations_are_refused_in_one_line(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert main(["train", *argv, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


def test_settings_build_the_ablation_configs() -> None:
    def lirl_of(*argv: str) -> LirlConfig:
        return new_config(build_parser().parse_args(["train", *argv])).lirl

    assert lirl_of("--agent", "lirl") == LirlConfig()
    ablation = ("--set", "lirl.maer=false", "--set", "lirl.lim=false", "--set", "lirl.fixed_n=3")
    assert lirl_of("--agent", "lirl", *ablation) == LirlConfig(maer=False, lim=False, fixed_n=3)
    assert lirl_of("--agent", "mb-i") == LirlConfig(maer=False, mspl=False)
    with pytest.raises(ValueError, match="mb-i is SAC with the imagination module only"):
        RunConfig(agent="mb-i")


def test_a_lirl_run_resumes_exactly_memory_priorities_and_uncertainty_included(
    tmp_path: Path,
) -> None:
    config = tiny("lirl", total_steps=100, checkpoint_every=100, lirl=LirlConfig(lim=False))
    first = train(config, tmp_path)
    resumed = build_run(replace(config, total_steps=200), tmp_path, resume=True)
    a, b = first.agent, resumed.agent
    assert a.writer.bank.count > 0 and float(a.mspl.uncertainty.max()) > 0
    assert np.array_equal(a.priorities.tree, b.priorities.tree)  # inner sums rebuilt exactly
    assert torch.equal(a.writer.bank.entries, b.writer.bank.entries)
    assert a.writer.mean_efficiency == b.writer.mean_efficiency
    assert np.array_equal(a.mspl.uncertainty, b.mspl.uncertainty)
    for x, y in zip(a.sac.online.parameters(), b.sac.online.parameters(), strict=True):
        assert torch.equal(x, y)
    draws = [
        run.agent.priorities.indices(run.buffer, 64, np.random.default_rng(5))
        for run in (first, resumed)
    ]
    assert all(np.array_equal(p, q) for p, q in zip(*draws, strict=True))
    resumed.release()  # the built run holds the directory until it is trained or let go
    assert train(replace(config, total_steps=200), tmp_path, resume=True).state.step == 200
    action = load_policy_controller(tmp_path).act(FakeCoverageEnv().reset()[0], {})
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)


def test_lirl_train_runs_an_ablation_from_the_command_line(tmp_path: Path) -> None:
    import json

    out = tmp_path / "run"
    argv = [
        "train",
        "--agent",
        "lirl",
        "--set",
        "lirl.lim=false",
        "--set",
        "lirl.fixed_n=3",
        "--scenario",
        FAKE_ID,
    ]
    argv += [
        "--steps",
        "40",
        "--set",
        "learning_starts=20",
        "--set",
        "sac.batch_size=16",
        "--set",
        "ddpg.batch_size=16",
        "--out",
        str(out),
    ]
    assert main([*argv, "--set", "eval_episodes=0", "--no-progress"]) == 0
    saved = json.loads((out / "config.json").read_text())
    assert saved["agent"] == "lirl"
    assert {k: saved["lirl"][k] for k in ("maer", "lim", "mspl", "fixed_n")} == {
        "maer": True, "lim": False, "mspl": True, "fixed_n": 3,
    }  # fmt: skip


def test_mb_i_trains_and_resumes_from_the_command_line(tmp_path: Path) -> None:
    import json

    out = tmp_path / "run"
    argv = ["train", "--agent", "mb-i", "--scenario", FAKE_ID, "--steps", "30"]
    argv += [
        "--set",
        "learning_starts=20",
        "--set",
        "sac.batch_size=16",
        "--set",
        "ddpg.batch_size=16",
        "--out",
        str(out),
    ]
    assert main([*argv, "--set", "eval_episodes=0", "--no-progress"]) == 0
    saved = json.loads((out / "config.json").read_text())
    assert (saved["agent"], saved["lirl"]["maer"], saved["lirl"]["lim"]) == ("mb-i", False, True)
    assert main(["train", "--resume", str(out), "--steps", "40", "--no-progress"]) == 0


def test_mb_i_trains_and_resumes_with_its_world_model_and_imagination(tmp_path: Path) -> None:
    no_parts = LirlConfig(maer=False, mspl=False)
    base = tiny("sac", total_steps=80, checkpoint_every=80)
    config = replace(base, agent="mb-i", lim=small_lim(), lirl=no_parts)
    first = train(config, tmp_path)
    a = first.agent
    assert a.world_model.updates > 0 and a.imagination.refreshed_at > 0
    resumed = build_run(replace(config, total_steps=120), tmp_path, resume=True)
    b = resumed.agent
    assert b.world_model.updates == a.world_model.updates
    assert b.imagination.refreshed_at == a.imagination.refreshed_at
    assert b.env_steps == a.env_steps == 80
    assert torch.equal(b.imagination.start_mean, a.imagination.start_mean)


def test_the_state_holds_the_posterior_mean_and_the_world_models_uncertainty() -> None:
    model = WorldModel(MAP_SPACE, 2, small_lim())
    agent = LIRL(MAP_SPACE, 2, LirlConfig(maer=False), SMALL, world_model=model, capacity=100)
    obs = {k: torch.as_tensor(v) for k, v in obs_at(7, 3).items()}
    with torch.no_grad():
        state = agent.sac.encoder(obs)
    assert torch.allclose(state[:, -4:-1], model.posterior(obs).mean)
    assert torch.allclose(state[:, -1], model.uncertainty(obs))


def test_the_state_blocks_name_each_part_with_its_width() -> None:
    model = WorldModel(MAP_SPACE, 2, small_lim())
    agent = LIRL(MAP_SPACE, 2, LirlConfig(), SMALL, world_model=model, capacity=100)
    obs = {k: torch.as_tensor(v) for k, v in obs_at(7, 3).items()}
    with torch.no_grad():
        state = agent.sac.encoder(obs)
    blocks = state_blocks(agent.sac.encoder)
    assert [name for name, _ in blocks] == ["φ", "P m", "z", "u"]
    assert sum(width for _, width in blocks) == state.shape[1]
    assert state_blocks(SAC(MAP_SPACE, 2, SMALL).encoder) == [("φ", 256)]


def test_a_standardised_latent_has_unit_norm() -> None:
    model = WorldModel(MAP_SPACE, 2, replace(small_lim(), latent_norm=True))
    agent = LIRL(MAP_SPACE, 2, LirlConfig(maer=False), SMALL, world_model=model, capacity=100)
    obs = {k: torch.as_tensor(v) for k, v in obs_at(7, 3).items()}
    with torch.no_grad():
        state = agent.sac.encoder(obs)
        mean = model.posterior(obs).mean
    z = state[:, -1 - mean.shape[1] : -1]
    assert torch.allclose(z.norm(dim=1), torch.ones(3), atol=1e-3)
    standardised = (mean - mean.mean(1, keepdim=True)) / mean.std(1, unbiased=False, keepdim=True)
    assert torch.allclose(z * math.sqrt(mean.shape[1]), standardised, atol=1e-3)


def test_maps_scaled_once_give_the_features_the_bytes_give() -> None:
    g = torch.Generator().manual_seed(0)
    maps = torch.randint(0, 256, (5, 12, 16, 16), dtype=torch.uint8, generator=g)
    obs = {"maps": maps, "lidar": torch.rand(5, 8, generator=g)}
    scaled = scale_maps(maps)
    assert torch.equal(scaled, maps.float().mul_(1.0 / 255.0))
    assert scaled.is_contiguous(memory_format=torch.channels_last)
    assert scale_maps(scaled) is scaled
    base = MapLidarEncoder((12, 16, 16), 8, EncoderConfig())
    with torch.no_grad():
        assert torch.equal(base(obs), base({**obs, "maps": scaled}))


def test_a_resume_refuses_a_component_flag_that_would_change_the_saved_agent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = [
        "train",
        "--agent",
        "lirl",
        "--set",
        "lirl.lim=false",
        "--scenario",
        FAKE_ID,
        "--steps",
        "40",
    ]
    argv += [
        "--set",
        "learning_starts=20",
        "--set",
        "sac.batch_size=16",
        "--set",
        "ddpg.batch_size=16",
        "--set",
        "eval_episodes=0",
    ]
    assert main([*argv, "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["train", "--resume", str(out), "--set", "lirl.mspl=false", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--set lirl.mspl" in err and err.count("\n") == 1


def test_a_lirl_run_stores_its_world_model_settings_and_an_older_run_keeps_its_schedule() -> None:
    from lirl.learners.lirl.config import LIMConfig
    from lirl.runs.config import config_from_dict, config_to_dict

    config = RunConfig(agent="lirl")
    assert config.lim == LIMConfig()  # saved in full, not as "the defaults of the day"
    older = config_to_dict(config)
    older["lim"] = None  # a config.json written before the LIM settings were stored
    restored = config_from_dict(older).lim
    assert restored is not None and restored.train_every == 1 and restored.rollout_every == 1
    # Saved before lim.rollout_every: imagination rolled afresh for every batch.
    without = config_to_dict(config)
    del without["lim"]["rollout_every"]
    kept = config_from_dict(without).lim
    assert (
        kept is not None and kept.rollout_every == 1 and kept.train_every == config.lim.train_every
    )
    # Saved before lirl.memory_read_dim: the raw memory read was in s_t.
    del without["lirl"]["memory_read_dim"]
    assert config_from_dict(without).lirl.memory_read_dim is None
    assert config_from_dict(config_to_dict(config)).lirl.memory_read_dim == 32
    with pytest.raises(ValueError, match="lirl.memory_read_dim"):
        LirlConfig(memory_read_dim=0)


@pytest.mark.filterwarnings("ignore:`torch.jit.script_method` is deprecated:DeprecationWarning")
def test_compile_wraps_the_sac_core_of_lirl(tmp_path: Path) -> None:  # torch's own warning
    # LIRL has no loss graph of its own: --compile compiles its SAC core's (MSPL inside).
    run = build_run(replace(tiny("lirl", lirl=LirlConfig(lim=False)), compile=True), tmp_path)
    assert hasattr(run.agent.sac.losses, "_torchdynamo_orig_callable")
