"""LIM with the kinematic prior (issue 21 §1): o_{t+1}'s maps are the warp of o_t + a residual."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

import lirl  # noqa: F401  (registers the lirl/* ids)
from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.random_steps import record_random_steps
from lirl.learners.replay import ReplayBuffer, SequenceBatch, SequenceSampler
from lirl.runs.config import RunConfig
from lirl.runs.factory import make_agent
from lirl.runs.training_loop import train
from lirl.world.config import EnvConfig
from lirl.world.curriculum import CurriculumConfig, RoomSpec, Stage
from lirl.world.egocentric_warp import contact_pose_change, warp_maps

CPU = torch.device("cpu")
KINEMATIC = LIMConfig(
    latent_dim=16, hidden_dim=64, feature_dim=64, decoder_channels=8, sequence_batch=8,
    prior="kinematic",
)  # fmt: skip


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    torch.set_num_threads(1)
    torch.manual_seed(0)


Office = tuple[ReplayBuffer, gym.spaces.Dict, EnvConfig]


@pytest.fixture(scope="module")
def office() -> Office:
    """150 random-action steps of the office world, its observation space and its config."""
    env = gym.make("lirl/Office-v0")
    world = env.unwrapped.config  # type: ignore[attr-defined]
    space = env.observation_space
    assert isinstance(space, gym.spaces.Dict)
    return record_random_steps(env, 150, seed=0), space, world


def sequences(buffer: ReplayBuffer, n: int = 8, seed: int = 0) -> SequenceBatch:
    return SequenceSampler(np.random.default_rng(seed)).sample(buffer, n, 5, CPU)


def first(seq: SequenceBatch) -> dict[str, torch.Tensor]:
    assert isinstance(seq.obs, dict)
    return {k: v[:, 0] for k, v in seq.obs.items()}


def warped(maps: torch.Tensor, action: torch.Tensor, world: EnvConfig) -> torch.Tensor:
    return torch.from_numpy(warp_maps(maps.numpy(), action.numpy(), world))


def quantised(mean: torch.Tensor) -> torch.Tensor:
    return mean.mul(255.0).round().to(torch.uint8)


def test_an_untrained_kinematic_model_predicts_the_warp_of_o0(office: Office) -> None:
    """The prior is what the model starts from: a fresh residual decoder adds nothing."""
    buffer, space, world = office
    model = WorldModel(space, 2, KINEMATIC, world=world)
    seq = sequences(buffer)
    obs = first(seq)
    (one,) = model.predict(obs, seq.action[:, :1])
    expected = warped(obs["maps"], seq.action[:, 0], world)
    assert torch.equal(quantised(one["maps"]), expected)
    assert (one["maps"] - expected.float() / 255).abs().max().item() <= 0.5 / 255


def test_open_loop_prediction_warps_its_own_quantised_predictions(office: Office) -> None:
    buffer, space, world = office
    model = WorldModel(space, 2, KINEMATIC, world=world)
    seq = sequences(buffer)
    obs = first(seq)
    predicted = model.predict(obs, seq.action[:, :3])
    expected = obs["maps"]
    for t, step in enumerate(predicted):
        expected = warped(expected, seq.action[:, t], world)
        assert torch.equal(quantised(step["maps"]), expected), t


def test_imagination_steps_from_the_warp_of_the_imagined_observation_by_the_policys_action(
    office: Office,
) -> None:
    buffer, space, world = office
    model = WorldModel(space, 2, KINEMATIC, world=world)
    with torch.no_grad():
        model.nets.termination[-1].bias.fill_(-50.0)  # type: ignore[operator]  # no row ends: both steps are kept
    obs = first(sequences(buffer, n=4))
    turn = torch.tensor([[0.8, 0.5]]).expand(4, 2)
    batch = model.imagine(obs, lambda o: turn, horizon=2)
    assert isinstance(batch.obs, dict) and isinstance(batch.next_obs, dict)
    assert len(batch) == 8 and batch.next_obs["maps"].dtype == torch.uint8
    step_one = batch.next_obs["maps"][:4]
    assert torch.equal(step_one, warped(obs["maps"], turn, world))
    assert torch.equal(batch.obs["maps"][4:], step_one)  # step 2 acts on step 1's imagination
    assert torch.equal(batch.next_obs["maps"][4:], warped(step_one, turn, world))


def test_the_kinematic_loss_is_finite_starts_below_the_plain_lims_and_one_step_lowers_it(
    office: Office,
) -> None:
    buffer, space, world = office
    seq = sequences(buffer)
    model = WorldModel(space, 2, KINEMATIC, world=world)
    plain = WorldModel(space, 2, replace(KINEMATIC, prior="none"))

    def loss(m: WorldModel) -> tuple[float, float]:
        torch.manual_seed(1)  # the same reparametrisation noise for every evaluation
        with torch.no_grad():
            total, parts = m.losses(seq)
        return total.item(), parts["wm/recon"].item()

    before, recon = loss(model)
    assert np.isfinite(before)
    assert recon < 0.5 * loss(plain)[1]  # o_1..o_L start from the warp, not from 0.5 per cell
    metrics = model.train_step(seq)
    assert all(np.isfinite(v) for v in metrics.values())
    assert loss(model)[0] < before


def test_the_swept_reward_is_the_warps_r_area_plus_the_head_in_prediction_and_imagination(
    office: Office,
) -> None:
    buffer, space, world = office
    torch.manual_seed(5)
    head = WorldModel(space, 2, KINEMATIC, world=world)
    torch.manual_seed(5)
    swept = WorldModel(space, 2, replace(KINEMATIC, reward="swept"), world=world)
    seq = sequences(buffer)
    obs = first(seq)
    area = np.empty(seq.action.shape[0])
    warp_maps(obs["maps"].numpy(), seq.action[:, 0].numpy(), world, swept_area=area)
    area_reward = torch.from_numpy(world.area_reward(area)).float()
    assert area_reward.max() > 0.1  # random driving sweeps new area on most steps
    (with_head,) = head.predict(obs, seq.action[:, :1])
    (with_sweep,) = swept.predict(obs, seq.action[:, :1])
    torch.testing.assert_close(with_sweep["reward"], with_head["reward"] + area_reward)
    act = seq.action[:, 0]
    torch.manual_seed(9)
    imagined_head = head.imagine(obs, lambda o: act, horizon=1)
    torch.manual_seed(9)
    imagined_sweep = swept.imagine(obs, lambda o: act, horizon=1)
    torch.testing.assert_close(imagined_sweep.reward, imagined_head.reward + area_reward)


def test_with_the_swept_reward_the_head_learns_the_rest_of_the_reward(office: Office) -> None:
    """Its loss is the head's error on r − R_area(warp of the real o_t by a_t)."""
    buffer, space, world = office
    seq = sequences(buffer)
    assert isinstance(seq.obs, dict)
    model = WorldModel(space, 2, replace(KINEMATIC, reward="swept"), world=world)
    with torch.no_grad():
        model.nets.reward[-1].weight.zero_()  # type: ignore[operator]
        model.nets.reward[-1].bias.zero_()  # type: ignore[operator]
        _, parts = model.losses(seq)
    length = seq.action.shape[1]
    area = np.empty(seq.action.shape[0] * length)
    maps = seq.obs["maps"][:, :length].flatten(0, 1).numpy()
    warp_maps(maps, seq.action.flatten(0, 1).numpy(), world, swept_area=area)
    rest = seq.reward - torch.from_numpy(world.area_reward(area)).float().view(-1, length)
    assert parts["wm/reward"].item() == pytest.approx(0.5 * rest.pow(2).mean().item(), rel=1e-5)


def test_with_contacts_the_warp_stops_at_known_obstacles_and_its_reward_charges_them(
    office: Office,
) -> None:
    buffer, space, world = office
    config = replace(KINEMATIC, reward="swept", contacts=True)
    model = WorldModel(space, 2, config, world=world)
    seq = sequences(buffer, n=16)
    obs, act = first(seq), seq.action[:, 0]
    warp = model.warp(obs["maps"], act)
    assert warp is not None
    change, stopped = contact_pose_change(obs["maps"].numpy(), act.numpy(), world)
    area = np.empty(len(act))
    moved = warp_maps(obs["maps"].numpy(), act.numpy(), world, pose_change=change, swept_area=area)
    assert torch.equal(warp.maps, torch.from_numpy(moved))
    expected = world.area_reward(area) - world.reward.collision_penalty * stopped
    assert warp.reward is not None
    torch.testing.assert_close(warp.reward, torch.from_numpy(expected).float())
    assert stopped.any()  # 150 random office steps run into walls


def test_a_swept_reward_without_the_kinematic_prior_is_refused_in_one_line() -> None:
    with pytest.raises(ValueError, match="set lim.prior='kinematic'") as error:
        LIMConfig(reward="swept")
    one_line_refusal(error)
    with pytest.raises(ValueError, match="lim.reward must be head or swept"):
        LIMConfig(prior="kinematic", reward="area")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="lim.contacts stops the kinematic warp") as error:
        LIMConfig(contacts=True)
    one_line_refusal(error)


def test_a_gate_without_a_world_is_refused_in_one_line(office: Office) -> None:
    _, space, _ = office
    with pytest.raises(ValueError, match="lim.gate compares the model with the kinematic warp"):
        WorldModel(space, 2, replace(KINEMATIC, prior="none", gate=True))
    with pytest.raises(ValueError, match="lim.gate must be true or false"):
        LIMConfig(gate="yes")  # type: ignore[arg-type]


def test_the_default_prior_is_the_papers_lim_and_ignores_a_world(office: Office) -> None:
    buffer, space, world = office
    assert LIMConfig().prior == "none"
    seq = sequences(buffer)
    torch.manual_seed(3)
    plain = WorldModel(space, 2, replace(KINEMATIC, prior="none"))
    torch.manual_seed(3)
    given = WorldModel(space, 2, replace(KINEMATIC, prior="none"), world=world)
    assert given.world is None
    for a, b in zip(plain.nets.parameters(), given.nets.parameters(), strict=True):
        assert torch.equal(a, b)
    obs = first(seq)
    predictions = zip(plain.predict(obs, seq.action), given.predict(obs, seq.action), strict=True)
    for ours, theirs in predictions:
        assert torch.equal(ours["maps"], theirs["maps"])


def walled_room(directory: Path) -> EnvConfig:
    """A 2.4 m room with walls, at the map-file robot's 0.075 m per pixel."""
    grid = np.zeros((32, 32), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(directory / "room.npy", grid)
    return EnvConfig.from_map_file(directory / "room.npy", 0.075)


def kinematic_run(world: EnvConfig | None, **overrides: object) -> RunConfig:
    """A LIRL run small enough to train a few hundred steps in seconds; ``world`` None:
    no coverage world (a refusal test names the env)."""
    lim = LIMConfig(
        latent_dim=4, hidden_dim=16, conv_channels=8, feature_dim=16, lidar_hidden=8,
        decoder_channels=4, start_pool=8, sequence_batch=4, train_every=2, rollout_every=4,
        prior="kinematic",
    )  # fmt: skip
    base = RunConfig(
        agent="lirl",
        env_id="lirl/Coverage-v0",
        env_kwargs={} if world is None else {"config": world.to_dict(), "max_episode_steps": 60},
        total_steps=300, n_envs=1, learning_starts=100, update_every=2, seed=3,
        buffer_capacity=400, eval_every=10**6, eval_episodes=0, checkpoint_every=10**6,
        log_every=10**6, progress=False, torch_threads=1, device="cpu",
        encoder=EncoderConfig(conv_channels=8, conv_layers=1, lidar_hidden=8, feature_dim=16),
        sac=SACConfig(batch_size=16, hidden=(16,)),
        lim=lim,
    )  # fmt: skip
    return replace(base, **overrides)  # type: ignore[arg-type]


def test_lirl_with_the_kinematic_prior_trains_end_to_end_on_a_walled_room(tmp_path: Path) -> None:
    world = walled_room(tmp_path)
    run = train(kinematic_run(world), tmp_path / "run")
    assert run.state.step == 300
    model = run.agent.world_model
    assert model is not None and model.world is not None
    assert model.updates >= 50  # (300 − 100) / 2 SAC updates, every 2nd trains the model
    assert model.cells == 1
    assert run.agent.imagination is not None and run.agent.imagination.pool is not None
    assert run.agent.world_model_metrics and all(
        np.isfinite(v) for v in run.agent.world_model_metrics.values()
    )


def test_the_gate_scores_the_model_against_the_warp_before_each_step(office: Office) -> None:
    buffer, space, world = office
    model = WorldModel(space, 2, replace(KINEMATIC, prior="none", gate=True), world=world)
    assert not model.imagining  # no score yet
    seq = sequences(buffer)
    metrics = model.train_step(seq)
    assert model.one_step_errors is not None
    mine, warp = model.one_step_errors
    assert metrics["wm/one_step_error"] == pytest.approx(mine)
    # An untrained plain LIM decodes ≈ 0.5 everywhere; the warp is most of the next frame.
    assert mine > 10 * warp > 0
    assert not model.imagining and metrics["wm/imagining"] == 0.0
    model.train_step(sequences(buffer, seed=1))
    assert model.one_step_errors[1] != warp  # a running mean over the steps
    restored = WorldModel(space, 2, replace(KINEMATIC, prior="none", gate=True), world=world)
    restored.load_state_dict(model.state_dict())
    assert restored.one_step_errors == model.one_step_errors
    model.one_step_errors = (0.001, 0.002)
    assert model.imagining


def test_the_gate_of_a_kinematic_model_opens_only_once_its_residual_helps(office: Office) -> None:
    """Its reference is its own warp: an untrained residual adds nothing, so it stays shut."""
    buffer, space, world = office
    model = WorldModel(space, 2, replace(KINEMATIC, contacts=True, gate=True), world=world)
    model.train_step(sequences(buffer))
    assert model.one_step_errors is not None
    mine, warp = model.one_step_errors
    assert mine == pytest.approx(warp, rel=1e-5)  # a tie: the gate needs the model to win
    assert not model.imagining


def test_a_gated_run_draws_no_imagined_row_while_its_model_trails_the_warp(
    tmp_path: Path,
) -> None:
    """A plain LIM after a hundred steps is far from the warp: the gate keeps every batch real."""
    world = walled_room(tmp_path)
    base = kinematic_run(world)
    assert base.lim is not None
    run = train(replace(base, lim=replace(base.lim, prior="none", gate=True)), tmp_path / "run")
    model, imagination = run.agent.world_model, run.agent.imagination
    assert model is not None and imagination is not None and model.updates >= 50
    assert model.one_step_errors is not None and not model.imagining
    assert imagination.pool is None  # never rolled out
    assert run.agent.world_model_metrics["wm/imagining"] == 0.0


def one_line_refusal(error: pytest.ExceptionInfo[ValueError]) -> str:
    message = str(error.value)
    assert "\n" not in message
    return message


def test_an_unknown_prior_is_refused_in_one_line() -> None:
    with pytest.raises(ValueError, match="lim.prior must be none or kinematic") as error:
        LIMConfig(prior="warp")  # type: ignore[arg-type]
    assert "'warp'" in one_line_refusal(error)


def test_a_kinematic_prior_without_a_world_is_refused_in_one_line(office: Office) -> None:
    _, space, _ = office
    with pytest.raises(ValueError, match="pass the coverage world") as error:
        WorldModel(space, 2, KINEMATIC)
    one_line_refusal(error)


def test_a_kinematic_run_on_an_env_without_a_coverage_world_is_refused_naming_it() -> None:
    space = gym.spaces.Dict({
        "maps": gym.spaces.Box(0, 255, (12, 16, 16), np.uint8),
        "lidar": gym.spaces.Box(0, 1, (8,), np.float32),
    })  # fmt: skip
    config = kinematic_run(None, env_id="Pendulum-v1")
    with pytest.raises(ValueError, match="lirl coverage world; 'Pendulum-v1'") as error:
        make_agent(config, space, gym.spaces.Box(-1, 1, (2,), np.float32), CPU)
    one_line_refusal(error)
    config = replace(config, env_id="lirl-test/NoSuchEnv-v0")
    with pytest.raises(ValueError, match="'lirl-test/NoSuchEnv-v0' has none") as error:
        make_agent(config, space, gym.spaces.Box(-1, 1, (2,), np.float32), CPU)
    one_line_refusal(error)


def test_a_kinematic_run_on_a_curriculum_of_changing_pixel_sizes_is_refused(
    tmp_path: Path,
) -> None:
    world = walled_room(tmp_path)
    rooms = CurriculumConfig(stages=(Stage(name="rooms", rooms=RoomSpec()),))
    config = kinematic_run(world, curriculum=rooms)
    env = gym.make("lirl/Coverage-v0", config=world.to_dict())
    with pytest.raises(ValueError, match="cells_per_pixel set") as error:
        make_agent(config, env.observation_space, env.action_space, CPU)
    one_line_refusal(error)
