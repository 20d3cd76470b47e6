"""Mission design in SI units: the mission, its design and the fastest safe retrieval,
unit parsing, presets, and the Monte Carlo dispersion (:mod:`.dispersion`)."""

from __future__ import annotations

from .design import Design, Mission, fastest
from .presets import PRESETS, preset

__all__ = ["PRESETS", "Design", "Mission", "fastest", "preset"]
