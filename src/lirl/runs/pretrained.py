"""Shipped pretrained agents: policy weights only, with the figures measured for each.

A model is two files in ``lirl/models/``: ``NAME.pt`` (the encoder and actor
state dicts, the run's config and the observation space, all plain tensors and
values, so ``torch.load(weights_only=True)`` reads it and no code runs) and
``NAME.json`` (its card: what it was trained on, how long, the evaluation
figures and the command that measured them, the SHA-256 of the weights, and
``presets``: the sensor preset it drives each world with, by scenario, which
``lirl demo`` uses and a refused ``lirl eval`` suggests).
``--agent pretrained:NAME`` works wherever a checkpoint path does (eval, demo, render).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from lirl.learners.sac import SAC
from lirl.runs.checkpoint import file_sha256, load_checkpoint, resolve_checkpoint
from lirl.runs.config import RunConfig, config_from_dict, config_to_dict
from lirl.runs.factory import make_agent, make_env
from lirl.runs.policy_controller import (
    PolicyController,
    described_training_world,
    load_agent,
    observed_stall_clock,
)

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
PREFIX = "pretrained:"
FORMAT = 1


def available_models(models_dir: Path = MODELS_DIR) -> dict[str, dict[str, Any]]:
    """Every shipped model's card, by name."""
    cards = {}
    for card in sorted(models_dir.glob("*.json")):
        cards[card.stem] = json.loads(card.read_text())
    return cards


def _space_to_dict(space: gym.spaces.Dict) -> dict[str, Any]:
    return {
        key: {
            "shape": list(box.shape),
            "dtype": str(box.dtype),
            "low": float(np.min(box.low)),
            "high": float(np.max(box.high)),
        }
        for key, box in space.spaces.items()
        if isinstance(box, gym.spaces.Box)
    }


def _space_from_dict(data: dict[str, Any]) -> gym.spaces.Dict:
    return gym.spaces.Dict(
        {
            key: gym.spaces.Box(v["low"], v["high"], tuple(v["shape"]), dtype=np.dtype(v["dtype"]))
            for key, v in data.items()
        }
    )


def export_policy(
    run: Path, name: str, card: dict[str, Any], models_dir: Path = MODELS_DIR
) -> Path:
    """Write the encoder and actor of ``run``'s latest good checkpoint as model ``name``."""
    if not name or any(c in name for c in "/\\:") or name.startswith("."):
        raise ValueError(f"model name {name!r} must be a plain file name (no '/', '\\', ':')")
    agent, config = load_agent(run)
    if not isinstance(agent, SAC):
        raise ValueError(
            f"{run}: only SAC-based agents are shipped as policies, not {config.agent}"
        )
    state, _ = load_checkpoint(resolve_checkpoint(Path(run)), with_buffer=False)
    space = _observation_space_of(config)
    models_dir.mkdir(parents=True, exist_ok=True)
    weights = models_dir / f"{name}.pt"
    payload = {
        "format": FORMAT,
        "config": config_to_dict(config),
        "observation_space": _space_to_dict(space),
        "action_dim": int(agent.action_dim),
        "policy": agent.policy_modules().state_dict(),
        "trained_steps": int(state["run"]["step"]),
    }
    torch.save(payload, weights)
    full_card = {**card, "name": name, "agent": config.agent, "sha256": file_sha256(weights)}
    (models_dir / f"{name}.json").write_text(json.dumps(full_card, indent=1) + "\n")
    return weights


def _observation_space_of(config: Any) -> gym.spaces.Dict:
    env = make_env(config)
    try:
        space = env.observation_space
        assert isinstance(space, gym.spaces.Dict)
        return space
    finally:
        env.close()


def load_pretrained(
    name: str, models_dir: Path = MODELS_DIR, deterministic: bool = True, seed: int | None = None
) -> PolicyController:
    """A controller for shipped model ``name`` (verified against its card; sampling from
    ``seed`` if not deterministic)."""
    payload = _verified_payload(name, models_dir)
    config = config_from_dict(payload["config"])
    space = _space_from_dict(payload["observation_space"])
    action_space = gym.spaces.Box(-1.0, 1.0, (int(payload["action_dim"]),), dtype=np.float32)
    torch.set_num_threads(1)
    agent = make_agent(config, space, action_space)
    agent.policy_modules().load_state_dict(payload["policy"])
    trained_on, trained_preset = described_training_world(config)
    steps = payload.get("trained_steps")
    return PolicyController(
        agent,
        action_space,
        deterministic=deterministic,
        observation_space=space,
        trained_on=trained_on,
        seed=seed,
        trained_preset=trained_preset,
        recommended_presets=recommended_presets(name, models_dir),
        stall_clock=observed_stall_clock(config),
        checkpoint=str(models_dir / f"{name}.pt"),
        checkpoint_step=int(steps) if isinstance(steps, int) else None,
    )


def recommended_presets(name: str, models_dir: Path = MODELS_DIR) -> dict[str, str]:
    """The sensor preset shipped model ``name`` drives each world with, by scenario
    (``office``, ``warehouse``, ``mapfile``...): its card's ``presets``, the one place
    that says so (``lirl demo`` and a refused ``lirl eval`` both read it)."""
    card = available_models(models_dir).get(name, {})
    presets = card.get("presets", {})
    if not isinstance(presets, dict):
        raise ValueError(
            f"pretrained model {name!r}: its card's presets must map worlds to presets"
        )
    return {str(world): str(preset) for world, preset in presets.items()}


def pretrained_run_config(name: str, models_dir: Path = MODELS_DIR) -> RunConfig:
    """The run config shipped model ``name`` was trained with (its robot, sensor, world)."""
    return config_from_dict(_verified_payload(name, models_dir)["config"])


def pretrained_policy(name: str, models_dir: Path = MODELS_DIR) -> tuple[str, dict[str, Any]]:
    """Shipped model ``name``'s agent kind and policy weights (encoder and actor)."""
    payload = _verified_payload(name, models_dir)
    return str(payload["config"]["agent"]), payload["policy"]


def _verified_payload(name: str, models_dir: Path) -> dict[str, Any]:
    cards = available_models(models_dir)
    if name not in cards:
        listed = ", ".join(sorted(cards)) or "none shipped"
        raise ValueError(f"unknown pretrained model {name!r}; available: {listed}")
    weights = models_dir / f"{name}.pt"
    if not weights.is_file() or file_sha256(weights) != cards[name]["sha256"]:
        raise ValueError(
            f"pretrained model {name!r}: {weights} is missing or does not match "
            "the SHA-256 on its card"
        )
    payload: dict[str, Any] = torch.load(weights, weights_only=True, map_location="cpu")
    return payload
