"""Every model shipped in the package loads safely, fits the size limit and acts."""

from __future__ import annotations

import numpy as np
import pytest

from lirl.runs.pretrained import MODELS_DIR, available_models, load_pretrained

SHIPPED = sorted(available_models())


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_model_loads_and_acts_within_its_bounds(name: str) -> None:
    assert (MODELS_DIR / f"{name}.pt").stat().st_size <= 10_000_000
    controller = load_pretrained(name)  # weights_only load, checked against the card's SHA-256
    assert controller.observation_space is not None
    observation = controller.observation_space.sample()
    action = controller.act(observation, {})
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    card = available_models()[name]
    assert card["evaluations"], "a shipped model's card carries its measured figures"


def test_each_card_names_the_preset_for_its_worlds_and_the_docs_agree() -> None:
    """The card is the one source of the preset a shipped model drives a world with."""
    import re
    from pathlib import Path

    from lirl.world.overrides import PRESETS

    cards = available_models()
    for name, card in cards.items():
        assert card["presets"], f"{name}: the card names no preset for any world"
        for world, preset in card["presets"].items():
            assert world in ("office", "warehouse", "outdoor", "mapfile"), (name, world)
            assert preset in PRESETS, (name, preset)
    root = Path(__file__).resolve().parents[2]
    command = re.compile(r"--agent pretrained:([\w-]+) --scenario (\w+) --preset ([\w-]+)")
    for page in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
        for name, world, preset in command.findall(page.read_text()):
            assert cards[name]["presets"][world] == preset, (page.name, name, world, preset)
