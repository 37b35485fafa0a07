"""Shared test set-up: headless matplotlib, paths, the yade runner."""
from __future__ import annotations

from typing import Callable

import matplotlib
import pytest

from tests.yaderun import bench_runner

matplotlib.use("Agg")  # no screen on CI


@pytest.fixture(scope="module")
def bench(tmp_path_factory) -> Callable[..., dict]:
    """``bench_tests.py`` runs, cached per test module (``tests.yaderun.bench_runner``)."""
    return bench_runner(tmp_path_factory.mktemp("bench"))
