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
