"""Fixtures of the web room's tests."""

from __future__ import annotations

import pytest

from tests.support.class_front import fronts


@pytest.fixture
def front():
    """start(class_dir, token=None, teacher_token=None): a front serving that class."""
    yield from fronts()
