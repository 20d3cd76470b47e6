"""The 3-D dumbbell's model: in-plane angle theta and out-of-plane angle phi, and the
tether's unit vector that the integrators use so that the tether may point along the orbit
normal.

Model notes section 9 give the angle equations (tau = Omega t, L~ = L/L_i, prime = d/dtau)::

    theta'' + 2 (L~'/L~)(theta' + 1) - 2 tan(phi) phi' (theta' + 1) + (3/2) sin 2 theta = 0
    phi''   + 2 (L~'/L~) phi' + [(theta' + 1)^2 + 3 cos^2 theta] sin phi cos phi = 0
    T / (m_bar Omega^2 L_i) = L~ [(theta'+1)^2 cos^2 phi + phi'^2 + 3 cos^2 theta cos^2 phi - 1]
                              - L~''

They are singular at phi = +-pi/2 (tan phi), so the integrators use the unit vector
instead.

Derivation of the unit-vector equation
--------------------------------------
Hill (orbital) frame of the centre of mass, rotating at Omega about the orbit normal:
x radial (the local vertical, outward), y along-track (the direction of motion), z along the
orbit normal r x v. The tether's unit vector, from end b to end a, is

    e = (cos phi cos theta, cos phi sin theta, sin phi),

so theta is measured from the local vertical toward the motion and phi toward the orbit
normal. The reduced mass m_bar carries the relative position rho = r_a - r_b = L e. To first
order in L/r (the dumbbell's approximation) its motion relative to the rotating frame, with
the tension T pulling the ends together, is the Clohessy-Wiltshire (Hill) equation

    rho'' + 2 z x rho' = G rho - (T / m_bar) e,      G = diag(3, 0, -1)

(nondimensional: lengths by L_i, time by 1/Omega, T by m_bar Omega^2 L_i). 2 z x rho' is the
Coriolis term; G rho is the centrifugal force plus the gravity gradient (3 x radially,
0 along-track, -z out of plane). With rho = L~ e, rho' = L~' e + L~ e',
rho'' = L~'' e + 2 L~' e' + L~ e'', division by L~ gives

    e'' = a - lambda e,
    a   = G e - 2 (L~'/L~) e' - 2 z x ((L~'/L~) e + e'),
    lambda = (T + L~'') / L~.

The constraint |e| = 1 fixes the multiplier: differentiating e.e = 1 twice gives
e.e'' = -|e'|^2, hence

    lambda = (e.a + |e'|^2) / |e|^2.

Off the constraint, with g = |e|^2 - 1, this lambda gives g'' = 0: the integrator's norm
error would random-walk (1e-5 over 200 time units of a fast spin at rtol 1e-10). The code
adds a Baumgarte term that vanishes on the constraint,

    lambda = (e.a + |e'|^2 + 2 k e.e' + (k^2 / 2) g) / |e|^2,   k = CONSTRAINT_RATE,

so that g'' + 2 k g' + k^2 g = 0: norm errors are critically damped over 1/k and stay at
the step error (1e-9 in the same run; E3 then drifts 3e-8 instead of 3e-5). The tension is
the constraint force,

    T / (m_bar Omega^2 L_i) = L~ lambda - L~''
                            = L~ (e.G e + |e'|^2 - 2 e.(z x e')) - L~''     (on |e| = 1)

and with e.G e = 3 cos^2 phi cos^2 theta - sin^2 phi, |e'|^2 = phi'^2 + cos^2 phi theta'^2 and
-2 e.(z x e') = 2 theta' cos^2 phi this is exactly the notes' formula above. Projecting
e'' = a - lambda e on the theta and phi directions gives the notes' two angle equations
(tests/dynamics/test_spatial.py integrates those independently).

Jacobi integral at fixed length (L~' = 0): the Coriolis force does no work in the rotating
frame, so |rho'|^2/2 - rho.G rho/2 is constant, i.e. (divided by L~^2, plus 3/2)

    E3 = |e'|^2 / 2 + e_z^2 / 2 + (3/2)(1 - e_x^2)
       = (phi'^2 + theta'^2 cos^2 phi)/2 + sin^2(phi)/2 + (3/2)(1 - cos^2 phi cos^2 theta),

equal to the planar E at phi = 0. E3 < 3/2 keeps e_x^2 > 0: the tether never reaches the
local horizontal (theta = +-pi/2), a certain libration. E3 >= 3/2 is no certain spin: the
3-D hold is not integrable, so its outcome is watched over a finite hold.

Plain floats and NumPy arrays in and out; the integrator, its result and the verdicts are in
:mod:`tetherdyn.dynamics.spatial`.

**Out-of-plane motion at an in-plane equilibrium, linearised** (model notes section 9).

At an in-plane equilibrium (theta' = 0, theta = x1*; :mod:`tetherdyn.core.equilibria`) the
phi equation linearised in phi (sin phi cos phi ~ phi; the in-plane equation's phi terms are
of second order, so theta stays at x1*) is

    phi'' + 2 (L~'/L~) phi' + (1 + 3 cos^2 x1*) phi = 0,

for the exponential law (L~'/L~ = -c~) Jacobian [[0, 1], [-w^2, 2 c~]] with
w^2 = 1 + 3 cos^2 x1* (between 2.5 and 4 on the lower branch, 1 and 2.5 on the upper),
eigenvalues c~ +- sqrt(c~^2 - w^2). Since c~^2 <= 9/16 < 1 <= w^2 it is a focus on both
branches: unstable (anti-damped) for retrieval, stable for deployment, a center at c~ = 0.
Over the reel-in tau_r = ln(R)/c~ the envelope grows by exp(c~ tau_r) = R, whatever c~ is
(:meth:`OutOfPlane.growth`); for any law the damping factor is exp(-int L~'/L~) = R too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks as _checks
from .linear import Linearisation

#: Rate (per unit tau) at which the Baumgarte term damps errors of |e| = 1 (module doc):
#: one orbital radian, slow enough to add no stiffness (k = 10 costs 50 % more steps).
CONSTRAINT_RATE = 1.0
#: Default hold of a 3-D run (nondimensional, 10 orbits; ended early at the first passage
#: of theta through +-pi/2). For E3 >= 3/2 the 3-D verdict is an observed passage, so the
#: hold must let slow near-separatrix motion show it. Measured (docs/guide): of 470 retrievals
#: to R = 10 from within 0.3 rad of the lower equilibrium and 0.3 rad out of plane, 3
#: (0.6 %) end "undetermined" with this hold, and a hold of 40 pi leaves the same 3 (they
#: librate: part of E3 is out-of-plane motion); of pure holds started with E3 uniform in
#: [3/2, 2), 17 % are undetermined after 20 pi and 10 % after 40 pi.
DEFAULT_HOLD_3D = 20.0 * math.pi


# --------------------------------------------------------------------------- kinematics


def unit_vector(theta: Any, phi: Any) -> np.ndarray:
    """The tether's unit vector in the Hill frame (x radial, y along-track, z orbit normal).

    Parameters
    ----------
    theta
        In-plane angle from the local vertical toward the motion, rad (scalar or array).
    phi
        Angle out of the orbital plane toward the orbit normal, rad.

    Returns
    -------
    numpy.ndarray
        e = (cos phi cos theta, cos phi sin theta, sin phi), shape (3, ...) (dimensionless).

    Examples
    --------
    >>> unit_vector(0.0, 0.0).tolist()
    [1.0, 0.0, 0.0]
    """
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    return np.array([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)])


def unit_rate(theta: Any, phi: Any, theta_rate: Any, phi_rate: Any) -> np.ndarray:
    """de/dtau of the unit vector :func:`unit_vector` for the angles and their rates.

    Parameters
    ----------
    theta, phi
        The angles, rad.
    theta_rate, phi_rate
        d theta / d tau and d phi / d tau (nondimensional, tau = Omega t).

    Returns
    -------
    numpy.ndarray
        e' = de/dtau, shape (3, ...) (per unit tau).

    Examples
    --------
    A tether along the local vertical turning in the plane moves along-track:

    >>> unit_rate(0.0, 0.0, 0.5, 0.0).tolist()
    [-0.0, 0.5, 0.0]
    """
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    dth, dph = np.asarray(theta_rate, float), np.asarray(phi_rate, float)
    c, s, ct, st = np.cos(ph), np.sin(ph), np.cos(th), np.sin(th)
    return np.array([-s * ct * dph - c * st * dth, -s * st * dph + c * ct * dth, c * dph])


def angles(e: Any, w: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The angles and their rates from the unit vector and its rate.

    Parameters
    ----------
    e
        The unit vector (need not be exactly unit), shape (3, ...).
    w
        Its rate de/dtau, shape (3, ...).

    Returns
    -------
    tuple of numpy.ndarray
        (theta, phi, theta', phi'): theta = atan2(e_y, e_x) in (-pi, pi] (not unwrapped),
        phi = atan2(e_z, |e_xy|) in [-pi/2, pi/2] (rad); theta' is infinite along the orbit
        normal (e_xy = 0), as the angle set is (rates per unit tau).

    Examples
    --------
    The inverse of :func:`unit_vector` and :func:`unit_rate`:

    >>> th, ph, dth, dph = angles(unit_vector(0.3, 0.2), unit_rate(0.3, 0.2, -0.1, 0.05))
    >>> [round(float(v), 12) for v in (th, ph, dth, dph)]
    [0.3, 0.2, -0.1, 0.05]
    """
    ex, ey, ez = (np.asarray(v, float) for v in e)
    wx, wy, wz = (np.asarray(v, float) for v in w)
    rho2 = ex * ex + ey * ey
    rho = np.sqrt(rho2)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_rate = (ex * wy - ey * wx) / rho2
        rho_rate = (ex * wx + ey * wy) / rho
        phi_rate = (rho * wz - ez * rho_rate) / (rho2 + ez * ez)
    return np.arctan2(ey, ex), np.arctan2(ez, rho), theta_rate, phi_rate


def energy3(e: Any, w: Any) -> np.ndarray:
    """The Jacobi integral of the hold from the unit vector (module docstring).

    Parameters
    ----------
    e, w
        The unit vector and its rate de/dtau, shape (3, ...).

    Returns
    -------
    numpy.ndarray
        E3 = |e'|^2/2 + e_z^2/2 + (3/2)(1 - e_x^2) (nondimensional; the planar E at
        phi = 0; < 3/2 is a certain libration).

    Examples
    --------
    >>> float(energy3(unit_vector(0.0, 0.0), [0.0, 0.0, 0.0]))  # at rest, hanging
    0.0
    """
    ex, _, ez = (np.asarray(v, float) for v in e)
    w = np.asarray(w, float)
    return 0.5 * np.sum(w * w, axis=0) + 0.5 * ez * ez + 1.5 * (1.0 - ex * ex)


def energy3_angles(theta: Any, phi: Any, theta_rate: Any, phi_rate: Any) -> np.ndarray:
    """The Jacobi integral E3 from the angles and their rates, as :func:`unit_rate` takes
    them (model notes section 9).

    Returns
    -------
    numpy.ndarray
        E3 = (phi'^2 + theta'^2 cos^2 phi)/2 + sin^2 phi / 2
        + (3/2)(1 - cos^2 phi cos^2 theta) (nondimensional).

    Examples
    --------
    The tether horizontal in the plane at rest sits on the separatrix:

    >>> float(energy3_angles(1.5707963267948966, 0.0, 0.0, 0.0))
    1.5
    """
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    dth, dph = np.asarray(theta_rate, float), np.asarray(phi_rate, float)
    c2 = np.cos(ph) ** 2
    return (0.5 * (dph * dph + dth * dth * c2) + 0.5 * np.sin(ph) ** 2
            + 1.5 * (1.0 - c2 * np.cos(th) ** 2))


# --------------------------------------------------------------------------- dynamics


def unit_vector_accel(ex: float, ey: float, ez: float, wx: float, wy: float, wz: float,
                      k: float) -> tuple[float, float, float, float]:
    """The unit vector's free acceleration and constraint multiplier (module docstring).

    Plain float arithmetic (arrays broadcast too): :mod:`tetherdyn.numerics.spatial` and the
    3-D dispersion engine compile this same function.

    Parameters
    ----------
    ex, ey, ez
        The unit vector e (dimensionless).
    wx, wy, wz
        Its rate e' (per unit tau).
    k
        L~'/L~ (per unit tau; 0 during a hold, -c~ during the exponential reel-in).

    Returns
    -------
    tuple of float
        (a_x, a_y, a_z, lambda): e'' = a - lambda e (per unit tau^2), lambda with the
        Baumgarte term of :data:`CONSTRAINT_RATE`.

    Examples
    --------
    At rest on the local vertical the gravity gradient pulls outward, 3 per unit tau^2,
    and the constraint takes it all:

    >>> unit_vector_accel(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    (3.0, -0.0, -0.0, 3.0)
    """
    ux, uy = k * ex + wx, k * ey + wy          # (L~'/L~) e + e', in-plane part
    ax = 3.0 * ex - 2.0 * k * wx + 2.0 * uy    # -2 z x u = (2 u_y, -2 u_x, 0)
    ay = -2.0 * k * wy - 2.0 * ux
    az = -ez - 2.0 * k * wz
    n2 = ex * ex + ey * ey + ez * ez
    kk = CONSTRAINT_RATE
    lam = (ex * ax + ey * ay + ez * az + wx * wx + wy * wy + wz * wz
           + 2.0 * kk * (ex * wx + ey * wy + ez * wz) + 0.5 * kk * kk * (n2 - 1.0)) / n2
    return ax, ay, az, lam


def _accel(y: Any, log_rate: float) -> tuple[float, float, float, float]:
    """:func:`unit_vector_accel` for the state y = (e, e')."""
    ex, ey, ez, wx, wy, wz = (float(v) for v in y)
    return unit_vector_accel(ex, ey, ez, wx, wy, wz, log_rate)


def rhs(y: Any, log_rate: float) -> list[float]:
    """The right-hand side of the unit-vector equation.

    Parameters
    ----------
    y
        The state (e_x, e_y, e_z, e_x', e_y', e_z').
    log_rate
        L~'/L~ (per unit tau).

    Returns
    -------
    list of float
        dy/dtau = (e', a - lambda e).

    Examples
    --------
    >>> [abs(v) for v in rhs([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0)]  # hanging at rest
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    ax, ay, az, lam = _accel(y, log_rate)
    return [float(y[3]), float(y[4]), float(y[5]),
            ax - lam * float(y[0]), ay - lam * float(y[1]), az - lam * float(y[2])]


def tension3(y: Any, length: float, rate: float, accel: float) -> float:
    """The 3-D tension from the state and the length (module docstring).

    Parameters
    ----------
    y
        The state (e, e').
    length, rate, accel
        L~, L~' and L~'' (lengths by L_i, time by 1/Omega).

    Returns
    -------
    float
        T / (m_bar Omega^2 L_i) = L~ lambda - L~'' (model notes section 9).

    Examples
    --------
    Hanging at rest at full length: the gravity gradient's 3 m_bar Omega^2 L_i:

    >>> tension3([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0, 0.0, 0.0)
    3.0
    """
    return length * _accel(y, rate / length)[3] - accel


# ---- out-of-plane motion at an equilibrium, linearised -------------------------------
@dataclass(frozen=True, kw_only=True)
class OutOfPlane(Linearisation):
    """Linearised out-of-plane motion at an in-plane equilibrium (module docstring): the
    fields of :class:`~tetherdyn.core.linear.Linearisation` (discriminant c~^2 - w^2, < 0
    for every c~ with equilibria: a focus) and the frequency w.

    Examples
    --------
    >>> from tetherdyn.core.spatial import out_of_plane
    >>> o = out_of_plane(0.205758, 0.3)
    >>> o.type, round(o.growth(10.0), 6)
    ('unstable focus', 10.0)
    """

    frequency: float
    """w = sqrt(1 + 3 cos^2 x1*), the natural frequency of small phi (per unit tau)."""

    @property
    def growth_rate(self) -> float:
        """Largest real part of the eigenvalues: the envelope's exponential rate (c~), per
        unit tau.

        >>> from tetherdyn.core.equilibria import equilibria
        >>> round(equilibria(0.3)[0].out_of_plane.growth_rate, 12)
        0.3
        """
        return float(self.eigenvalues[0].real)

    def growth(self, ratio: float) -> float:
        """Growth factor of small phi over the reel-in to R = ``ratio`` (L_i / L_f):
        exp(Re lambda_max tau_r), tau_r = ln(R)/c~; for the focus exactly R (1/R, a damping,
        for a deployment).

        >>> from tetherdyn.core.equilibria import equilibria
        >>> round(equilibria(0.3)[0].out_of_plane.growth(10.0), 9)
        10.0
        """
        c = 0.5 * self.trace
        _, r, tau_r = _checks.reel_in(c, ratio)
        if tau_r == 0.0:
            return 1.0
        if self.discriminant < 0.0:  # a focus: Re lambda = c~, exp(c~ ln(R)/c~) = R
            return r
        return math.exp(self.growth_rate * tau_r)


def out_of_plane(theta: float, c: float) -> OutOfPlane:
    """Linearised phi motion at the in-plane equilibrium angle ``theta`` (rad), rate c~.

    Parameters
    ----------
    theta : float
        The in-plane equilibrium angle x1*, rad.
    c : float
        Nondimensional reel rate c~.

    Returns
    -------
    OutOfPlane
        The linearisation, its eigenvalues and type.

    Examples
    --------
    >>> from tetherdyn.core.spatial import out_of_plane
    >>> round(out_of_plane(0.205758, 0.3).frequency, 6)
    1.968444
    """
    theta = _checks.finite("theta (rad)", theta)
    c = _checks.finite("c (nondimensional reel rate c~)", c)
    w2 = 1.0 + 3.0 * math.cos(theta) ** 2
    return OutOfPlane.of(np.array([[0.0, 1.0], [-w2, 2.0 * c]]), 2.0 * c, w2,
                         frequency=math.sqrt(w2))
