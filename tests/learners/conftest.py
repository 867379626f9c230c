"""The learners' tests share the fixtures of tests/learning_fixtures.py (one torch thread)."""

from tests.learning_fixtures import _one_thread  # noqa: F401  (autouse)
