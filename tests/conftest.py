"""Fixtures shared by several test modules."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """`CPMP_CACHE_DIR` for a module of motion tests: one folder under pytest's base
    temporary directory, so each small roadmap is built once per session and the user's
    cache is left alone. A module takes it with
    `pytestmark = pytest.mark.usefixtures("cache_dir")`."""
    path = tmp_path_factory.getbasetemp() / "cpmp_cache"
    path.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CPMP_CACHE_DIR", str(path))
        yield path
