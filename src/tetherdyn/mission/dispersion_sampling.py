"""Sampling and statistics of the Monte Carlo dispersions: the error model (:class:`Sigmas`),
the standard-normal draws, the perturbed samples of a mission, the containers the engines
fill, Wilson intervals and percentiles.

Plain SI floats in (rad, rad/s, relative fractions); the samples are nondimensional
(tau = Omega t). The same seed gives the same draws: ``numpy.random.default_rng(seed)``,
one (6, N) standard-normal array in the order of :data:`SIGMA_NAMES`, whatever sigmas are
zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks

#: The error sources, in the order of the rows of the standard-normal draws.
SIGMA_NAMES = ("theta", "rate", "c", "length_final", "phi", "phi_rate")
#: Relative sigmas (fractions) among them.
RELATIVE = ("c", "length_final")
#: Out-of-plane sigmas: need the 3-D engine.
OUT_OF_PLANE = ("phi", "phi_rate")
#: Largest relative sigma: at 0.2 a sample needs a 5-sigma error to reach c <= 0 or
#: L_f <= 0; larger ones are not small errors, and such samples would be meaningless.
MAX_RELATIVE_SIGMA = 0.2
#: Largest sample count (about 100 MB of per-sample arrays).
MAX_SAMPLES = 10**7
#: Percentiles reported (order statistics, ``method="inverted_cdf"``: no interpolation, so a
#: spinning sample's infinite amplitude stays infinite).
PERCENTILES = (5, 50, 95, 99)
#: Two-sided 95 % normal quantile of the Wilson intervals.
Z95 = 1.959963984540054


def parse_relative(text: Any, name: str) -> float:
    """A relative sigma: a plain fraction (``0.02``) or a percentage (``2%``), >= 0."""
    s = str(text).strip()
    scale = 1.0
    if s.endswith("%"):
        s, scale = s[:-1].strip(), 0.01
    try:
        value = float(s) * scale
    except ValueError:
        raise ValueError(f"{name}: cannot read {text!r} as a relative error (a fraction "
                         "such as 0.02, or a percentage such as 2%)") from None
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{name}: must be a finite relative error >= 0, got {text!r}")
    return value


@dataclass(frozen=True)
class Sigmas:
    """Standard deviations of the independent Gaussian errors (SI; relative for c, L_f)."""

    theta: float = 0.0
    """Start angle, rad."""
    rate: float = 0.0
    """Start rate d theta/dt, rad/s."""
    c: float = 0.0
    """Reel rate c, relative (0.02 for 2 %)."""
    length_final: float = 0.0
    """Final length L_f, relative."""
    phi: float = 0.0
    """Out-of-plane start angle, rad (3-D engine)."""
    phi_rate: float = 0.0
    """Out-of-plane start rate, rad/s (3-D engine)."""

    def validated(self) -> Sigmas:
        for k in SIGMA_NAMES:
            v = _checks.nonnegative(f"sigma {k}", getattr(self, k))
            if k in RELATIVE and v > MAX_RELATIVE_SIGMA:
                raise ValueError(f"sigma {k} must be at most {MAX_RELATIVE_SIGMA:g} "
                                 f"({100 * MAX_RELATIVE_SIGMA:g} %), got {v:g}: a larger "
                                 "relative error reaches zero within a few sigma")
        return self

    @property
    def out_of_plane(self) -> bool:
        return any(getattr(self, k) > 0.0 for k in OUT_OF_PLANE)

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in SIGMA_NAMES}


def check_samples(samples: Any) -> int:
    """A sample count: an integer from 1 to ``MAX_SAMPLES``."""
    if (isinstance(samples, bool) or not isinstance(samples, (int, np.integer))
            or not 1 <= samples <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer from 1 to {MAX_SAMPLES:g}, got "
                         f"{samples!r}")
    return int(samples)


def draws(samples: int, seed: int | None) -> np.ndarray:
    """The standard-normal draws of ``samples`` samples: shape (6, samples), rows in the
    order of :data:`SIGMA_NAMES`, from ``numpy.random.default_rng(seed)``."""
    return np.random.default_rng(seed).standard_normal((len(SIGMA_NAMES), samples))


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (no continuity correction)."""
    if n <= 0:
        raise ValueError(f"n must be >= 1, got {n!r}")
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def percentiles(x: np.ndarray) -> dict[str, float | None]:
    vals = np.percentile(x, PERCENTILES, method="inverted_cdf")
    return {str(p): float(v) for p, v in zip(PERCENTILES, vals, strict=True)}


# --------------------------------------------------------------------------- samples


@dataclass
class Samples:
    """The perturbed starts and manoeuvres, nondimensional (tau = Omega t)."""

    theta0: np.ndarray
    omega0: np.ndarray
    """d theta/d tau."""
    c_tilde: np.ndarray
    ratio: np.ndarray
    phi0: np.ndarray
    phi_rate0: np.ndarray
    """d phi/d tau."""


@dataclass
class Outcomes:
    """What an engine returns per sample (nondimensional)."""

    energy: np.ndarray
    """End-of-reel-in energy (E, or E3 in 3-D); a lower bound where the fast pass retired
    the sample as certainly spinning."""
    spin: np.ndarray
    """Ends spinning (planar: E >= 3/2)."""
    amplitude: np.ndarray
    """Final in-plane libration amplitude, rad (inf when spinning)."""
    tension_min: np.ndarray
    """Least rigid tension over the reel-in and hold, T / (m_bar Omega^2 L_i)."""
    out_of_plane_amplitude: np.ndarray | None = None
    """Max |phi| over a hold after the reel-in, rad (3-D; inf unless oscillating)."""
    undetermined: np.ndarray | None = None
    """3-D: E3 >= 3/2 and no passage of pi/2 within the hold (neither verdict certain)."""
    rechecked: int = 0
    tension_rechecked: int = 0
    failed: int = 0
    evals: int = 0


def nominal_start(m: Any, ct: float) -> float:
    """The mission's theta0, or the recommended start (the lower equilibrium; 0 when the
    reel-in is too fast for one), as :func:`tetherdyn.mission.design.design` takes it."""
    from tetherdyn.core.equilibria import equilibria

    if m.theta0 is not None:
        return float(m.theta0)
    eqs = equilibria(ct)
    return next((e.theta for e in eqs if e.branch in ("lower", "merged")), 0.0)


def samples_of(m: Any, sig: Sigmas, z: np.ndarray, n: int) -> Samples:
    """The perturbed samples of a validated mission around its nominal start."""
    from .design import nondimensional

    omega, c, ct, _ = nondimensional(m)
    theta0 = nominal_start(m, ct)
    c_i = c * (1.0 + sig.c * z[2])
    lf_i = m.length_final * (1.0 + sig.length_final * z[3])
    if np.any(c_i <= 0.0) or np.any(lf_i <= 0.0) or np.any(lf_i >= m.length_initial):
        raise ValueError("a sample drew a reel rate c <= 0 or a final length outside "
                         "(0, L_i): the relative sigmas are too large for this mission")
    s = Samples(theta0=theta0 + sig.theta * z[0], omega0=(m.omega0 + sig.rate * z[1]) / omega,
                c_tilde=c_i / omega, ratio=m.length_initial / lf_i,
                phi0=sig.phi * z[4], phi_rate0=sig.phi_rate * z[5] / omega)
    tau_r = np.log(s.ratio) / s.c_tilde
    if m.stop_ramp * omega > 2.0 * float(tau_r.min()):
        raise ValueError(f"the stop ramp ({m.stop_ramp:g} s) is longer than twice the "
                         f"shortest sampled reel-in ({2 * tau_r.min() / omega:g} s)")
    return s
