"""Fixtures for the tests."""

import pytest

from buoyland.config import Config


@pytest.fixture
def cfg() -> Config:
    return Config()
