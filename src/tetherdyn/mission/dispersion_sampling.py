"""Sampling of the Monte Carlo dispersions: the error model (:class:`Sigmas`), the
standard-normal draws and the perturbed samples of a mission (:class:`Samples`, what the
engines take; what they return and its statistics: :mod:`.dispersion_result`).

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


def parse_relative(text: Any, name: str) -> float:
    """Read a relative sigma: a plain fraction (``0.02``) or a percentage (``2%``), >= 0.

    Parameters
    ----------
    text
        The value as given (str or number).
    name
        The option's name, for the error message.

    Returns
    -------
    float
        The fraction (dimensionless).

    Raises
    ------
    ValueError
        Unreadable, negative or not finite.

    Examples
    --------
    >>> parse_relative("2%", "--sigma-c"), parse_relative(0.01, "--sigma-length-final")
    (0.02, 0.01)
    """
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
    """Standard deviations of the independent Gaussian errors (SI; relative for c, L_f).

    Parameters
    ----------
    theta
        Start angle, rad.
    rate
        Start rate d theta/dt, rad/s.
    c
        Reel rate c, relative (0.02 for 2 %).
    length_final
        Final length L_f, relative.
    phi
        Out-of-plane start angle, rad (any phi or phi_rate > 0 runs the 3-D engine).
    phi_rate
        Out-of-plane start rate d phi/dt, rad/s.

    Examples
    --------
    >>> s = Sigmas(theta=0.01, c=0.02).validated()
    >>> s.out_of_plane, s.as_dict()["c"]
    (False, 0.02)
    """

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
        """These sigmas, checked: all >= 0, the relative ones at most ``MAX_RELATIVE_SIGMA``.

        Returns
        -------
        Sigmas
            ``self``.

        Raises
        ------
        ValueError
            A sigma out of range.

        Examples
        --------
        >>> Sigmas(c=0.5).validated()  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: sigma c must be at most 0.2 (20 %), got 0.5: ...
        """
        for k in SIGMA_NAMES:
            v = _checks.nonnegative(f"sigma {k}", getattr(self, k))
            if k in RELATIVE and v > MAX_RELATIVE_SIGMA:
                raise ValueError(f"sigma {k} must be at most {MAX_RELATIVE_SIGMA:g} "
                                 f"({100 * MAX_RELATIVE_SIGMA:g} %), got {v:g}: a larger "
                                 "relative error reaches zero within a few sigma")
        return self

    @property
    def out_of_plane(self) -> bool:
        """Whether an out-of-plane sigma is > 0 (the samples need the 3-D engine).

        Examples
        --------
        >>> Sigmas(phi=1e-3).out_of_plane
        True
        """
        return any(getattr(self, k) > 0.0 for k in OUT_OF_PLANE)

    def as_dict(self) -> dict[str, float]:
        """The sigmas by name, in the order of :data:`SIGMA_NAMES` (SI, relative for c, L_f).

        Returns
        -------
        dict
            Plain floats (the JSON ``sigmas``).

        Examples
        --------
        >>> list(Sigmas().as_dict())
        ['theta', 'rate', 'c', 'length_final', 'phi', 'phi_rate']
        """
        return {k: float(getattr(self, k)) for k in SIGMA_NAMES}


def check_samples(samples: Any) -> int:
    """Check a sample count: an integer from 1 to ``MAX_SAMPLES``.

    Parameters
    ----------
    samples
        The count N.

    Returns
    -------
    int
        N.

    Examples
    --------
    >>> check_samples(1000)
    1000
    """
    if (isinstance(samples, bool) or not isinstance(samples, (int, np.integer))
            or not 1 <= samples <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer from 1 to {MAX_SAMPLES:g}, got "
                         f"{samples!r}")
    return int(samples)


def draws(samples: int, seed: int | None) -> np.ndarray:
    """The standard-normal draws of a Monte Carlo run.

    Parameters
    ----------
    samples
        Number of samples N.
    seed
        Seed of ``numpy.random.default_rng`` (None: fresh entropy).

    Returns
    -------
    numpy.ndarray
        Shape (6, N), rows in the order of :data:`SIGMA_NAMES` (dimensionless); the same
        seed gives the same draws.

    Examples
    --------
    >>> z = draws(4, 0)
    >>> z.shape, bool((z == draws(4, 0)).all())
    ((6, 4), True)
    """
    return np.random.default_rng(seed).standard_normal((len(SIGMA_NAMES), samples))


# --------------------------------------------------------------------------- samples


@dataclass
class Samples:
    """The perturbed starts and manoeuvres, nondimensional (tau = Omega t).

    Parameters
    ----------
    theta0, omega0
        Start angle (rad) and d theta/d tau, per sample.
    c_tilde, ratio
        Reel rate c~ = c / Omega and R = L_i / L_f, per sample.
    phi0, phi_rate0
        Start out of plane (rad) and d phi/d tau, per sample (zeros in the plane).

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones(2)
    >>> Samples(0.1 * one, 0 * one, 0.2 * one, 10 * one, 0 * one, 0 * one).ratio.tolist()
    [10.0, 10.0]
    """

    theta0: np.ndarray
    """Start angle, rad."""
    omega0: np.ndarray
    """d theta/d tau."""
    c_tilde: np.ndarray
    """c~ = c / Omega."""
    ratio: np.ndarray
    """R = L_i / L_f."""
    phi0: np.ndarray
    """Start out of plane, rad."""
    phi_rate0: np.ndarray
    """d phi/d tau."""

    def __repr__(self) -> str:
        """How many samples, and whether any leaves the plane; sizes, not the draws."""
        from tetherdyn.files.reprs import dataclass_repr

        spatial = bool(np.any(self.phi0) or np.any(self.phi_rate0))
        return dataclass_repr(self, f"{np.size(self.theta0)} samples"
                                    f"{', out of the plane' if spatial else ''}")


def nominal_start(m: Any, ct: float) -> float:
    """The nominal start angle of a mission, as :func:`tetherdyn.mission.design.design`
    takes it.

    Parameters
    ----------
    m
        A :class:`~tetherdyn.mission.spec.Mission`.
    ct
        Its reel rate c~ (nondimensional).

    Returns
    -------
    float
        The mission's theta0, or the recommended start: the lower equilibrium
        asin(4 c~ / 3) / 2 (0 when the reel-in is too fast for one), rad.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0)
    >>> round(nominal_start(m, 0.2), 6) == round(0.5 * math.asin(0.8 / 3), 6)
    True
    """
    from tetherdyn.core.equilibria import equilibria

    if m.theta0 is not None:
        return float(m.theta0)
    eqs = equilibria(ct)
    return next((e.theta for e in eqs if e.branch in ("lower", "merged")), 0.0)


def samples_of(m: Any, sig: Sigmas, z: np.ndarray, n: int) -> Samples:
    """The perturbed samples of a validated mission around its nominal start.

    Parameters
    ----------
    m
        A validated :class:`~tetherdyn.mission.spec.Mission` (SI) whose stop ramp is
        resolved (seconds; :func:`tetherdyn.mission.dispersion.resolved` resolves
        ``"auto"``).
    sig
        The :class:`Sigmas` (rad, rad/s, relative).
    z
        Standard-normal draws, shape (6, N) (:func:`draws`).
    n
        N.

    Returns
    -------
    Samples
        Nondimensional starts, c~ and R per sample.

    Raises
    ------
    ValueError
        A stop ramp still ``"auto"``, a sample with c <= 0 or L_f outside (0, L_i), or a
        stop ramp longer than twice the shortest sampled reel-in.

    Examples
    --------
    >>> from tetherdyn.mission.spec import check_mission, Mission
    >>> m = check_mission(Mission(altitude=300e3, mass_a=1e5, mass_b=518.0,
    ...                      length_initial=20.7e3, length_final=2.07e3,
    ...                      duration=3 * 3600.0, stop_ramp=240.0))
    >>> s = samples_of(m, Sigmas(c=0.02), draws(3, 0), 3)
    >>> bool((s.ratio == 10.0).all()), s.c_tilde.shape
    (True, (3,))
    """
    from .spec import AUTO, nondimensional

    if m.stop_ramp == AUTO:
        raise ValueError("the mission's stop ramp is 'auto': resolve it first "
                         "(tetherdyn.mission.dispersion.resolved), the ramp it flies")
    orbit_rate, c, ct, _ = nondimensional(m)
    theta0 = nominal_start(m, ct)
    c_i = c * (1.0 + sig.c * z[2])
    lf_i = m.length_final * (1.0 + sig.length_final * z[3])
    if np.any(c_i <= 0.0) or np.any(lf_i <= 0.0) or np.any(lf_i >= m.length_initial):
        raise ValueError("a sample drew a reel rate c <= 0 or a final length outside "
                         "(0, L_i): the relative sigmas are too large for this mission")
    s = Samples(theta0=theta0 + sig.theta * z[0], omega0=(m.omega0 + sig.rate * z[1]) / orbit_rate,
                c_tilde=c_i / orbit_rate, ratio=m.length_initial / lf_i,
                phi0=sig.phi * z[4], phi_rate0=sig.phi_rate * z[5] / orbit_rate)
    tau_r = np.log(s.ratio) / s.c_tilde
    if m.stop_ramp * orbit_rate > 2.0 * float(tau_r.min()):
        raise ValueError(f"the stop ramp ({m.stop_ramp:g} s) is longer than twice the "
                         f"shortest sampled reel-in ({2 * tau_r.min() / orbit_rate:g} s)")
    return s
