"""Two point masses in inverse-square gravity on an elastic tether that cannot push.

The tether vector rho = r_a - r_b is free (two degrees of freedom); its unstretched length
L0(t) follows the length law. With l = |rho|:

    T = max(0, EA (l - L0) / L0 + D (l' - L0'))   if l > L0,   else 0 (slack)
    rho'' = dg - (T / m_bar) rho / l,      M R'' = m_a g(r_a) + m_b g(r_b)

so a slack tether is a real event: both masses fly free until it tightens again. The run
starts with the tether stretched by the rigid model's initial tension, T0 / EA, and moving
with the law, so that a stiff tether follows the rigid model without a start-up transient.

A controller flies this tether through a winch: :mod:`tetherdyn.fidelity.elastic`.

**The elastic two-mass model flying a controller of :mod:`tetherdyn.core.control` through
a winch, each law from the model's own state (issue 25)**.

With a rigid tether a controller sets the length (a rate law) or the tension (a tension law)
directly. With an elastic tether it can only drive the winch: the winch pays out or reels in
the *unstretched* (deployed) length l_u, and the tension is the spring-damper tension of the
stretched tether, as in :mod:`tetherdyn.fidelity.elastic`::

    T = max(0, EA (l - l_u) / l_u + D (l' - l_u'))   if l > l_u,   else 0 (slack)
    rho'' = dg - (T / m_bar) rho / l,      M R'' = m_a g(r_a) + m_b g(r_b)

with l the stretched length, the length of rho (m), EA the axial stiffness (N), D the
damping (N s/m). The law reads the model's measured state: L~ = l / L_i,
L~' = l' / (L_i Omega0), theta' = (phi' - nu') / Omega0 (phi the tether's polar angle, nu
the CM's), and the command L~c(tau) is the manoeuvre's length law (held at 1/R after it).

**The winch.** *Tension laws* (rupp, saturated, kissel): a **brake winch**. The law's
commanded tension T_w = m_bar Omega0^2 L_i T~ is the force of the winch's motor (or brake)
on the tether at the drum; the drum, of effective mass m_w = J / r_d^2 (kg; J its moment of
inertia, r_d its radius) referred to the tether, pays out under the difference::

    m_w l_u'' = T - T_w

so the tether's tension follows the command through the tether-reel mode (reduced mass
mu = m_bar m_w / (m_bar + m_w), angular frequency sqrt(EA / (l_u mu)), rad/s). On that mode's
slow manifold T = T_w + m_w l_u'': the drum's inertia adds to the end masses in the radial
equation, so the run differs from the rigid controlled run (whose tension is T_w exactly) at
first order in m_w / m_bar, for any EA. m_w -> 0 is the ideal tension source, the rigid
limit. The winch mass is :data:`WINCH_MASS` unless given.

*Rate laws* (rate-damping): a **speed-controlled winch**, ideal (its speed loop much faster
than the libration: no time constant). The winch sets the unstretched length's rate from the
law, with the libration rate measured from the tether's direction::

    l_u' / l_u = Omega0 s(tau) (-c~ + k theta')

and the reel stops when ln(l_u / L_i) reaches the dumbbell's target -ln R + c~ D / 2 (D the
stop ramp), then runs the ramp s over D and holds l_u (s = 0), as
:mod:`tetherdyn.core.control`'s rate law. The tether stretches by T / EA under the reel, so
the run differs from the rigid one at first order in the strain, 1 / EA, with a smooth stop
(D > 0). An abrupt stop pushes: the rigid tether takes the push as an impulse, the elastic
one goes slack after it, and the gap does not shrink with EA (an outside audit measured
0.031 rad at every EA from 1e5 to 1e8 N at c~ = 0.5, R = 2).

Both start as the rigid runs do, on the slow manifold of the tether's axial mode: a tension
law with l = L_i, l' = L_i Omega0 L~c'(0) and l_u set so that the spring tension is the
commanded one with no strain rate; a rate law with l_u = L_i, l_u' from the law, and the
tether stretched by the rigid model's initial tension over EA, moving with the reel.

The remaining difference from the dumbbell is that of every two-mass model in exact
gravity, O(L / r) (:mod:`tetherdyn.fidelity.inertial`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import control as _control
from tetherdyn.core import limits
from tetherdyn.core.model import tension as rigid_tension

from . import gravity, manoeuvre, runs
from .gravity import frame_angles, pair_gravity
from .manoeuvre import Manoeuvre, SILength, initial_orbit
from .runs import Trajectory, planar_trajectory, run_model, scan_pieces


def check_tether(stiffness: float, damping: float) -> tuple[float, float]:
    """EA and D within the ranges of :mod:`tetherdyn.core.limits`.

    Parameters
    ----------
    stiffness : float
        Axial stiffness EA, N.
    damping : float
        Damping D, N s/m.

    Returns
    -------
    (float, float)
        EA (N) and D (N s/m).

    Raises
    ------
    ValueError
        Either out of its range (the message gives it).

    Examples
    --------
    >>> check_tether(1e7, 50)
    (10000000.0, 50.0)
    """
    ea = _checks.bounded("EA (axial stiffness)", stiffness, limits.MIN_STIFFNESS,
                         limits.MAX_STIFFNESS, "N", "from a rubber band to a steel bar")
    dmp = _checks.bounded("damping D", damping, 0.0, limits.MAX_DAMPING, "N s/m")
    return ea, dmp


def spring_tension(ea: float, dmp: float, stretched: float, rate: float, rest: float,
                   rest_rate: float) -> float:
    """The tether's tension T = max(0, EA (l - L0) / L0 + D (l' - L0')), 0 where slack.

    Parameters
    ----------
    ea, dmp : float
        EA (N) and D (N s/m).
    stretched, rate : float
        The stretched length l (m) and its rate (m/s).
    rest, rest_rate : float
        The unstretched length L0 (m) and its rate (m/s).

    Returns
    -------
    float
        T, N.

    Examples
    --------
    >>> spring_tension(1e6, 0.0, 1001.0, 0.0, 1000.0, 0.0), spring_tension(1e6, 0, 999, 0, 1e3, 0)
    (1000.0, 0.0)
    """
    if stretched <= rest:
        return 0.0
    return max(0.0, ea * (stretched - rest) / rest + dmp * (rate - rest_rate))


def spring_tensions(ea: float, dmp: float, stretched, rate, rest, rest_rate) -> np.ndarray:
    """:func:`spring_tension` on arrays (the same law, vectorised).

    >>> spring_tensions(1e6, 0.0, np.array([1001.0, 999.0]), 0.0, 1000.0, 0.0).tolist()
    [1000.0, 0.0]
    """
    pull = np.maximum(0.0, ea * (stretched - rest) / rest + dmp * (rate - rest_rate))
    return np.where(stretched > rest, pull, 0.0)


def simulate_elastic(m: Manoeuvre, stiffness: float, *, damping: float = 0.0,
                     rtol: float = 1e-10, samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                     max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                     progress=None) -> Trajectory:
    """Run the elastic two-mass model: a tether of axial stiffness EA and damping D that
    carries no compression, so slack is a real event.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    stiffness : float
        EA, N.
    damping : float
        D, N s/m.
    rtol : float
        DOP853 relative tolerance.
    samples_per_unit : float
        Samples per unit tau.
    max_steps, progress
        The step cap and progress callback, as :func:`~tetherdyn.fidelity.runs.run_model`.

    Returns
    -------
    Trajectory
        With the exact slack intervals (tau) and tension extremes (N); ``extra["stretch"]``
        is the stretched length |rho| (m).

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_elastic(m, 1e7)
    >>> r.model, r.state, len(r.slack_intervals)
    ('elastic, EA = 1e+07 N', 'oscillating', 2)
    """
    ea, dmp = check_tether(stiffness, damping)
    mb = m.m_bar
    length = SILength(m)

    def tension_of(t: float, s: np.ndarray) -> float:
        rx, ry, wx, wy = s[4:8]
        stretched = math.hypot(rx, ry)
        L0, L0d, _ = length(t)
        return spring_tension(ea, dmp, stretched, (rx * wx + ry * wy) / stretched, L0, L0d)

    def f(t: float, s: np.ndarray) -> list[float]:
        X, Y, VX, VY, rx, ry, wx, wy = s
        ax, ay, dgx, dgy = pair_gravity(X, Y, rx, ry, m, False)
        k = tension_of(t, s) / (mb * math.hypot(rx, ry))
        return [VX, VY, ax, ay, wx, wy, dgx - k * rx, dgy - k * ry]

    def margin(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """l - L0 (m), vectorised: the tether is slack where it is <= 0."""
        return np.hypot(s[4], s[5]) - length.arrays(t, reel)[0]

    def margin_rate(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """d(l - L0)/dt = (rho . rho') / l - L0' (m/s), vectorised."""
        rx, ry, wx, wy = s[4:8]
        return (rx * wx + ry * wy) / np.hypot(rx, ry) - length.arrays(t, reel)[1]

    def tensions(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """T (N) as ``tension_of``, vectorised."""
        rx, ry, wx, wy = s[4:8]
        stretched = np.hypot(rx, ry)
        L0, L0d, _ = length.arrays(t, reel)
        return spring_tensions(ea, dmp, stretched, (rx * wx + ry * wy) / stretched, L0, L0d)

    x0, y0, vx0, vy0 = initial_orbit(m, False)
    L0, L0d, L0dd = length(0.0)
    scale = mb * m.orbit_rate**2 * m.length_initial
    t0 = max(0.0, float(rigid_tension(m.theta0, m.omega0, 1.0, L0dd / (m.length_initial *
                                                                         m.orbit_rate**2))) * scale)
    strain = t0 / ea
    l0, ld0 = L0 * (1 + strain), L0d * (1 + strain)
    phi_dot = vy0 / x0 + m.omega0 * m.orbit_rate
    c, sn = math.cos(m.theta0), math.sin(m.theta0)
    s0 = [x0, y0, vx0, vy0, l0 * c, l0 * sn, ld0 * c - l0 * phi_dot * sn,
          ld0 * sn + l0 * phi_dot * c]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-9, 1e-9, 1e-12, 1e-12]
    t, s, nfev, pieces = run_model("the elastic model", f, s0, m, rtol=rtol, atol=atol,
                                   samples_per_unit=samples_per_unit, max_steps=max_steps,
                                   progress=progress)
    # slack where l <= L0, located exactly on the dense output (not from events, which
    # miss two crossings inside one step), and the exact extremes of the tension
    slack = scan_pieces(pieces, margin, m, deriv=margin_rate)
    ext = scan_pieces(pieces, tensions, m)
    nu, nu_dot = frame_angles(s[0], s[1], s[2], s[3])
    phi = np.unwrap(np.arctan2(s[5], s[4]))
    stretch = np.hypot(s[4], s[5])
    dphi = (s[4] * s[7] - s[5] * s[6]) / (stretch * stretch)
    return planar_trajectory(f"elastic, EA = {ea:g} N", m, t, phi - nu,
                             (dphi - nu_dot) / m.orbit_rate, tensions(t, s), ext, slack.intervals,
                             nfev, {"stretch": stretch}, rigid=False)


# ---- a controller flown through a winch ----------------------------------------------
#: Default effective mass of the brake winch's drum referred to the tether, J / r_d^2 (kg):
#: a small drum, 2 % of a 500 kg end body.
WINCH_MASS = 10.0
#: The winch masses allowed (kg): from a drum of grams to one heavier than most end bodies.
MIN_WINCH_MASS, MAX_WINCH_MASS = 1e-3, 1e6
#: Newton iterations that set the start's unstretched length (quadratic convergence from
#: the undamped strain: three reach round-off for any tether in the limits).
START_ITERATIONS = 6
def check_winch_mass(winch_mass: float) -> float:
    """The brake winch's effective mass m_w (kg) within [:data:`MIN_WINCH_MASS`,
    :data:`MAX_WINCH_MASS`].

    >>> check_winch_mass(10)
    10.0
    """
    return _checks.bounded("winch mass", winch_mass, MIN_WINCH_MASS, MAX_WINCH_MASS, "kg",
                           "the drum's J / r^2 referred to the tether")


def _state_rates(m: Manoeuvre, s: np.ndarray) -> tuple[float, float, float]:
    """(l, l', theta'~) of a state: the stretched length (m), its rate (m/s) and the
    nondimensional libration rate (phi' - nu') / Omega0."""
    X, Y, VX, VY, rx, ry, wx, wy = s[:8]
    l2 = rx * rx + ry * ry
    ell = math.sqrt(l2)
    nu_dot = (X * VY - Y * VX) / (X * X + Y * Y)
    return ell, (rx * wx + ry * wy) / ell, ((rx * wy - ry * wx) / l2 - nu_dot) / m.orbit_rate


def _pair_rhs(m: Manoeuvre, j2: bool, s: np.ndarray, tension: float) -> list[float]:
    """The pair's 8 rates under tether tension ``tension`` (N)."""
    X, Y, VX, VY, rx, ry, wx, wy = s[:8]
    ax, ay, dgx, dgy = gravity.pair_gravity(X, Y, rx, ry, m, j2)
    k = tension / (m.m_bar * math.hypot(rx, ry))
    return [VX, VY, ax, ay, wx, wy, dgx - k * rx, dgy - k * ry]


def _start(m: Manoeuvre, j2: bool, l0: float, ld0: float) -> list[float]:
    """The pair's initial 8 states: CM at perigee, tether of length l0 (m) and rate ld0
    (m/s) at theta0 with theta0'."""
    x0, y0, vx0, vy0 = manoeuvre.initial_orbit(m, j2)
    phi_dot = vy0 / x0 + m.omega0 * m.orbit_rate
    c, sn = math.cos(m.theta0), math.sin(m.theta0)
    return [x0, y0, vx0, vy0, l0 * c, l0 * sn, ld0 * c - l0 * phi_dot * sn,
            ld0 * sn + l0 * phi_dot * c]


#: Absolute tolerances of the pair's states (m, m/s), as :mod:`tetherdyn.fidelity.elastic`.
PAIR_ATOL = [1e-7, 1e-7, 1e-10, 1e-10, 1e-9, 1e-9, 1e-12, 1e-12]


def simulate_elastic_controlled(m: Manoeuvre, control: str, stiffness: float,  # noqa: PLR0913 (documented entry point; options keyword-only)
                                gains: dict[str, float] | None = None, *,
                                damping: float = 0.0, winch_mass: float = WINCH_MASS,
                                j2: bool = False, rtol: float = 1e-10,
                                samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                                max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                                progress=None) -> Trajectory:
    """The elastic two-mass model flying a controller through its winch (module docstring).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (its law the command; circular orbit, planar).
    control : str
        A name of :data:`tetherdyn.core.control.CONTROLLERS`.
    stiffness : float
        EA, N.
    gains : dict, optional
        The law's gains (defaults for the others).
    damping : float
        D, N s/m.
    winch_mass : float
        m_w of a tension law's brake winch, kg (a rate law's winch is ideal: not used).
    j2, rtol, samples_per_unit, max_steps, progress
        As :func:`~tetherdyn.fidelity.inertial.simulate_inertial`.

    Returns
    -------
    Trajectory
        theta (rad), the spring tension (N) and its exact extremes, the exact slack
        intervals (l <= l_u), ``tau_reel`` (the rate law's stop, state dependent);
        ``extra``: ``length`` (stretched l, m), ``length_unstretched`` (l_u, m),
        ``reel_rate`` (l_u', m/s), and for a tension law ``winch_tension`` (T_w, N).

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_elastic_controlled(m, "rate-damping", 1e6, {"k": 0.6})
    >>> r.model, r.state, round(r.tau_reel, 3)
    ('elastic, EA = 1e+06 N, rate-damping', 'oscillating', 1.896)
    """
    ctl = _control.get_controller(control)
    gp = ctl.params(gains)
    ctl.check_law(m.law)
    ea, dmp = check_tether(stiffness, damping)
    if m.spatial or m.eccentricity > 0.0:
        raise ValueError("the controlled elastic model is planar on a circular orbit")
    run = _Run(m, control, ea, dmp, j2, rtol, samples_per_unit, max_steps, progress)
    if ctl.kind == _control.TENSION:
        return _tension_law(run, gp, check_winch_mass(winch_mass))
    return _rate_law(run, gp)


@dataclass(frozen=True)
class _Run:
    """One controlled run's settings, as :func:`simulate_elastic_controlled` checked them:
    the manoeuvre, the law's name, EA (N), D (N s/m), J2 and the integrator's options."""

    m: Manoeuvre
    control: str
    ea: float
    dmp: float
    j2: bool
    rtol: float
    samples_per_unit: float
    max_steps: float | None
    progress: Any


def _tension_law(run: _Run, gp: np.ndarray, mw: float) -> Trajectory:
    """A tension law through the brake winch of mass ``mw`` (kg): state (pair, l_u,
    l_u')."""
    m, ea, dmp, j2 = run.m, run.ea, run.dmp, run.j2
    w, li, mb = m.orbit_rate, m.length_initial, m.m_bar
    scale = mb * w * w * li
    command = manoeuvre.SILength(m)

    def winch(t: float, s: np.ndarray) -> tuple[float, float]:
        """(T, T_w): the spring tension and the law's winch force, N."""
        ell, ld, om = _state_rates(m, s)
        lc = command(t)[0] / li
        t_w = scale * _control.commanded_tension(gp[0], gp[1], gp[2], gp[3], gp[4], ell / li,
                                                 ld / (li * w), om, lc)
        return spring_tension(ea, dmp, ell, ld, s[8], s[9]), t_w

    def f(t: float, s: np.ndarray) -> list[float]:
        T, t_w = winch(t, s)
        return [*_pair_rhs(m, j2, s, T), s[9], (T - t_w) / mw]

    # the start: l = L_i, l' the command's; l_u with T = T_w and no strain rate
    ld0 = command(0.0)[1]
    t_c0 = scale * _control.commanded_tension(gp[0], gp[1], gp[2], gp[3], gp[4], 1.0,
                                              ld0 / (li * w), m.omega0, 1.0)
    x = 1.0 / (1.0 + max(t_c0, 0.0) / ea)  # l_u / l
    for _ in range(START_ITERATIONS):  # EA (1/x - 1) + D l' (1 - x) = T_c0
        g = ea * (1.0 / x - 1.0) + dmp * ld0 * (1.0 - x) - t_c0
        x -= g / (-ea / (x * x) - dmp * ld0)
    s0 = [*_start(m, j2, li, ld0), li * x, ld0 * x]
    atol = [*PAIR_ATOL, 1e-9, 1e-12]
    def hint(s: np.ndarray) -> str:
        period = 2.0 * math.pi * math.sqrt(s[8] / (ea * (1.0 / mw + 1.0 / mb)))
        return (f"the tether-reel mode's period, {period:.3g} s, sets the step: a heavier "
                "--winch-mass or a softer --elastic tether runs in fewer")

    t, s, nfev, pieces = runs.run_model("the elastic model", f, s0, m, rtol=run.rtol,
                                        atol=atol, samples_per_unit=run.samples_per_unit,
                                        max_steps=run.max_steps, progress=run.progress,
                                        hint=hint)
    t_w = np.array([winch(float(tk), s[:, i])[1] for i, tk in enumerate(t)])

    def tension(tt: np.ndarray, ss: np.ndarray, tag) -> np.ndarray:
        """The spring tension (N), l_u' a state."""
        return _tensions(ea, dmp, ss, ss[9])

    return _trajectory(run, t, s, [(*p, None) for p in pieces], nfev, m.t_reel * w, tension,
                       {"reel_rate": s[9], "winch_tension": t_w})


def _rate_law(run: _Run, gp: np.ndarray) -> Trajectory:
    """A rate law through the ideal speed-controlled winch: state (pair, l_u); the reel's
    run, its stop ramp and the hold in three pieces."""
    m, ea, dmp, j2 = run.m, run.ea, run.dmp, run.j2
    w, li = m.orbit_rate, m.length_initial
    c, k = m.c, gp[0]

    def reel_rate(s: np.ndarray, scale: float) -> float:
        """l_u' (m/s) at reel fraction ``scale``."""
        return s[8] * w * _control.rate_log(k, c, _state_rates(m, s)[2], scale)

    def rhs(scale_of):
        def f(t: float, s: np.ndarray) -> list[float]:
            lud = reel_rate(s, scale_of(t))
            ell, ld, _ = _state_rates(m, s)
            return [*_pair_rhs(m, j2, s, spring_tension(ea, dmp, ell, ld, s[8], lud)), lud]
        return f

    # the start: l_u = L_i, the tether stretched by the rigid model's tension, moving with
    # the reel (T~ = L~ [(w0 + 1)^2 - 1 + 3 cos^2 theta0] - L~'', L~'' = r^2 + k theta0'')
    r0 = _control.rate_log(k, c, m.omega0, 1.0)
    om_dot0 = -2.0 * r0 * (1.0 + m.omega0) - 1.5 * math.sin(2.0 * m.theta0)
    t0 = m.m_bar * w * w * li * ((m.omega0 + 1.0) ** 2 - 1.0 + 3.0 * math.cos(m.theta0) ** 2
                                 - (r0 * r0 + k * om_dot0))
    lud0 = li * w * r0
    strain = max(t0, 0.0) / (ea + dmp * lud0)  # EA e + D l_u' e = T0
    s0 = [*_start(m, j2, li * (1.0 + strain), lud0 * (1.0 + strain)), li]
    pieces, nfev, tau_reel = runs.fly_rate_law(
        "the elastic model", rhs, s0, m, 8, rtol=run.rtol, atol=[*PAIR_ATOL, 1e-9],
        max_steps=run.max_steps, progress=run.progress)
    t, s, owned = runs.sample_pieces(pieces, m, run.samples_per_unit)
    scales = np.zeros(t.size)
    for p, own in zip(pieces, owned, strict=True):
        scales[own] = [p[3](float(tk)) for tk in t[own]]
    lud = np.array([reel_rate(s[:, i], scales[i]) for i in range(t.size)])

    def tension(tt: np.ndarray, ss: np.ndarray, scale_of) -> np.ndarray:
        """The spring tension (N) on a piece whose reel fraction is ``scale_of``."""
        ud = np.array([reel_rate(ss[:, i], scale_of(float(tk)))
                       for i, tk in enumerate(np.atleast_1d(tt))])
        return _tensions(ea, dmp, ss, ud)

    return _trajectory(run, t, s, pieces, nfev, tau_reel, tension, {"reel_rate": lud})


def _tensions(ea: float, dmp: float, ss: np.ndarray, lud: np.ndarray) -> np.ndarray:
    """Spring tensions (N) of states ``ss`` with reel rates ``lud`` (m/s), vectorised."""
    rx, ry, wx, wy = ss[4:8]
    ell = np.hypot(rx, ry)
    return spring_tensions(ea, dmp, ell, (rx * wx + ry * wy) / ell, ss[8], lud)


def _trajectory(run: _Run, t: np.ndarray, s: np.ndarray, pieces: list, nfev: int,
                tau_reel: float, tension, extra: dict) -> Trajectory:
    """The run as a :class:`Trajectory`: the spring tension's exact extremes and its slack
    (l <= l_u) on each piece's dense output (``tension(t, s, tag)``, the piece's tag its
    4th element), theta relative to the CM's vertical; ``extra`` (its ``reel_rate`` first)
    after the stretched and unstretched lengths."""
    m = run.m
    w = m.orbit_rate
    ext = runs.scan_pieces(pieces, tension, m)

    def margin(tt: np.ndarray, ss: np.ndarray, tag) -> np.ndarray:
        """l - l_u (m): slack where <= 0."""
        return np.hypot(ss[4], ss[5]) - ss[8]

    slack = runs.scan_pieces(pieces, margin, m)
    nu, nu_dot = gravity.frame_angles(s[0], s[1], s[2], s[3])
    phi = np.unwrap(np.arctan2(s[5], s[4]))
    stretch = np.hypot(s[4], s[5])
    dphi = (s[4] * s[7] - s[5] * s[6]) / (stretch * stretch)
    tens = np.zeros(t.size)
    for p, own in zip(pieces, _owned(t, pieces), strict=True):
        tens[own] = tension(t[own], s[:, own], p[3])
    return runs.planar_trajectory(
        f"elastic, EA = {run.ea:g} N, {run.control}", m, t, phi - nu, (dphi - nu_dot) / w,
        tens, ext, slack.intervals, nfev,
        {"length": stretch, "length_unstretched": s[8], **extra},
        rigid=False, tau_reel=tau_reel)


def _owned(t: np.ndarray, pieces: list) -> list[np.ndarray]:
    """Which samples each piece owns (the first its start, each its end), as
    :func:`tetherdyn.fidelity.runs.sample_pieces` and ``integrate`` sample them."""
    return [((t >= a) if j == 0 else (t > a)) & (t <= b)
            for j, (_, a, b, _) in enumerate(pieces)]
