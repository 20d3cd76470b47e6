"""Mission design in SI units: the mission, its design and the fastest safe retrieval,
unit parsing, presets, and the Monte Carlo dispersion (:mod:`.dispersion`)."""

from __future__ import annotations

from .config import PRESETS, preset
from .design import Design
from .search import fastest
from .spec import Mission

__all__ = ["PRESETS", "Design", "Mission", "fastest", "preset"]
