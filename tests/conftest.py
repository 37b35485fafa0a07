"""Shared test set-up: headless matplotlib, paths, the yade runner."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # no screen on CI
