"""Third-party trainers work on the environment unchanged, and episodes can be saved as media."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lirl.world.config import EnvConfig
from lirl.world.env import CoverageEnv
from lirl.world.render import save_path_png, save_video


def flat_extractor() -> type:
    """SB3's default NatureCNN needs images of at least 36×36; flatten the small maps instead."""
    import gymnasium as gym
    import torch
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class FlatMaps(BaseFeaturesExtractor):
        def __init__(self, space: gym.spaces.Dict) -> None:
            size = int(np.prod(space["maps"].shape)) + int(np.prod(space["lidar"].shape))
            super().__init__(space, features_dim=64)
            self.net = torch.nn.Sequential(torch.nn.Linear(size, 64), torch.nn.ReLU())

        def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
            maps = obs["maps"].flatten(1) / 255.0
            return self.net(torch.cat([maps, obs["lidar"]], dim=1))

    return FlatMaps


def test_stable_baselines3_sac_trains_a_few_hundred_steps(room_config: EnvConfig) -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    model = sb3.SAC(
        "MultiInputPolicy",
        CoverageEnv(room_config),
        buffer_size=1_000,
        learning_starts=100,
        batch_size=32,
        train_freq=4,
        policy_kwargs={
            "net_arch": [32, 32],
            "features_extractor_class": flat_extractor(),
            "normalize_images": False,
        },
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300
    action, _ = model.predict(CoverageEnv(room_config).reset(seed=1)[0], deterministic=True)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)


def test_path_png_and_episode_gif_are_written(room_config: EnvConfig, tmp_path: Path) -> None:
    env = CoverageEnv(room_config, render_mode="rgb_array")
    env.reset(seed=0)
    frames = []
    for _ in range(5):
        env.step(np.array([1.0, 0.5], dtype=np.float32))
        frames.append(env.render())
    png = save_path_png(env.world, env.path, tmp_path / "path.png")
    gif = save_video(frames, tmp_path / "episode.gif")  # type: ignore[arg-type]
    with Image.open(png) as image:
        assert image.size[0] > 0
    with Image.open(gif) as animation:
        assert animation.n_frames == 5


def test_mp4_is_written_when_ffmpeg_is_available(room_config: EnvConfig, tmp_path: Path) -> None:
    pytest.importorskip("imageio_ffmpeg")
    env = CoverageEnv(room_config, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render() for _ in range(3)]
    video = save_video(frames, tmp_path / "episode.mp4")  # type: ignore[arg-type]
    assert video.stat().st_size > 0


def test_mp4_of_odd_sized_frames_holds_every_frame(tmp_path: Path) -> None:
    """libx264 refuses odd sides; ffmpeg then wrote an empty file and no error."""
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    frames = [np.full((63, 81, 3), 40 * i, dtype=np.uint8) for i in range(4)]
    video = save_video(frames, tmp_path / "odd.mp4")
    with imageio.get_reader(video) as reader:
        assert reader.count_frames() == 4
        assert reader.get_data(0).shape == (64, 82, 3)


def test_a_path_picture_tells_the_episode_and_colours_the_path_by_time(
    room_config: EnvConfig, tmp_path: Path
) -> None:
    from matplotlib.collections import LineCollection
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    from lirl.world.render import EpisodeFacts, path_figure

    env = CoverageEnv(room_config)
    env.reset(seed=0)
    times = [0.0]
    for _ in range(40):
        env.step(np.array([1.0, 0.4], dtype=np.float32))
        times.append(env.world.sim_time)
    facts = EpisodeFacts(
        agent="pretrained:sac-rooms",
        map_name="room.npy",
        coverage_pct=12.34,
        minutes=times[-1] / 60.0,
        collisions=3,
    )
    figure = path_figure(env.world, env.path, times=times, facts=facts)
    ax = figure.axes[0]
    title = ax.get_title()
    assert "pretrained:sac-rooms on room.npy" in title
    assert f"coverage 12.3 % in {times[-1] / 60:.1f} min, 3 collisions" in title
    legend = {text.get_text() for text in ax.get_legend().get_texts()}
    assert {"start", "end", "covered", "path (colour: time)"} <= legend
    (trail,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    moments = np.asarray(trail.get_array())
    np.testing.assert_allclose(moments, np.asarray(times[1:]) / 60.0)
    colours = trail.to_rgba(moments)
    assert len(np.unique(colours.round(3), axis=0)) > 20  # early and late path differ
    assert not np.allclose(colours[0], colours[-1])
    (bar,) = [a for a in ax.artists if isinstance(a, AnchoredSizeBar)]
    assert bar.txt_label.get_text().endswith(" m")
    png = save_path_png(env.world, env.path, tmp_path / "path.png", times=times, facts=facts)
    with Image.open(png) as image:
        assert "pretrained:sac-rooms on room.npy" in image.info["Title"]
        assert "3 collisions" in image.info["Title"]


def test_unknown_video_suffix_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        save_video([np.zeros((4, 4, 3), dtype=np.uint8)], tmp_path / "episode.avi")
