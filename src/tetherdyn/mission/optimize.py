"""Time-optimal retrieval: the shortest reel-in profile that ends librating, taut, at rest.

:func:`optimize` solves, by direct collocation (CasADi's Opti with IPOPT; Legendre points
of degree 3 on ``nodes`` equal intervals of the free final time), the optimal-control
problem (nondimensional: tau = Omega t, L~ = L / L_i, T~ = T / (m_bar Omega^2 L_i))::

    minimise  tau_f  over  L~(tau), theta0
    subject to, for each start theta0 + delta (delta in {-e, 0, +e}, e the angle error):
        theta'' = -2 (L~'/L~)(1 + theta') - (3/2) sin 2 theta      (model notes, section 1)
        T~ = L~ [(theta' + 1)^2 - 1 + 3 cos^2 theta] - L~''  >=  limit + margin  throughout
        T~ <= the largest tension (if given);  L~ (5/2 - 2E) >= limit + margin after the
        reel (the hold's least tension, bands.hold_tension_factor: exact for 2E >= 1/4, a
        lower bound below);  E(tau_f) = theta'^2/2 + (3/2) sin^2 theta
        <= (3/2) sin^2(amplitude limit) (1 - ENERGY_MARGIN)
    and  L~(0) = 1, L~(tau_f) = 1/R, L~'(tau_f) = L~''(tau_f) = 0 (the reel stops at rest,
    smoothly: no stop impulse), L~' <= 0 (the tether only shortens), |L~'| and |L~''| within
    the reel's limits (if given).

The states are (theta, theta') of each start and (L~, L~', L~'') shared; the control is the
jerk L~''' (piecewise constant, at most ``JERK_MAX``, with a small penalty ``JERK_WEIGHT``
int jerk^2 that picks a smooth profile among near-optimal ones). The start leaves L~'(0)
free, as every built-in law does (the start's pull). The first guess is the fastest
exponential design (:func:`tetherdyn.mission.search.fastest`): its stop ramp ends at rest
with zero L~'', so it is feasible here wherever its jerk is within ``JERK_MAX`` (within the
margins, which its checks leave), and the optimum is then no longer.

Every optimum is re-flown (:func:`verify`) with the project's own integrator
(:func:`tetherdyn.simulate`, law ``table:`` of the exported profile) and designed
(:func:`tetherdyn.mission.design.design` with the table, the optimum's theta0 and the same
angle error): ``go`` needs the solver's success, the re-flown amplitude and least tension
within ``AGREE_AMPLITUDE`` and ``AGREE_TENSION`` of the optimiser's, and the design's GO.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from tetherdyn.core import scaling
from tetherdyn.core.laws import make_law

from .spec import Mission, check_mission, energy_limit, nondimensional

#: Collocation intervals (each with 3 Legendre points) by default.
NODES = 60
#: Margin kept above the tension limit at the collocation points (m_bar Omega^2 L_i), so
#: that the tension between them, re-flown, stays above it too.
TENSION_MARGIN = 2e-3
#: Relative margin kept below the end-energy limit.
ENERGY_MARGIN = 2e-3
#: Fractions of each interval where the tension of the collocation polynomials is checked
#: after a solve (between the collocation points, where the optimum may dip): a dip deeper
#: than half the margin solves again with a wider one.
CHECK_POINTS = np.linspace(0.0, 1.0, 10)[1:-1]
#: Weight of int jerk^2 dtau in the objective (against tau_f, of order 1-10).
JERK_WEIGHT = 1e-6
#: Largest jerk |L~'''| (nondimensional, L_i Omega^3): the tension's slope jumps by at most
#: twice this between intervals, so the samplers that find its minima (parabolas through
#: samples) stay within the margin of it (the exponential law's smooth stop has ~1).
JERK_MAX = 1.0
#: Re-flown and optimised results agree when the amplitudes differ by at most this (rad,
#: 0.05 deg) and the least tensions by at most this fraction of m_bar Omega^2 L_i.
AGREE_AMPLITUDE = math.radians(0.05)
AGREE_TENSION = 5e-3
#: Solves at most: the first, then again (from it) with a wider tension margin while the
#: tension between the collocation points dips more than half the margin below it.
REFINE_ROUNDS = 4
#: IPOPT's iteration cap and tolerance.
MAX_ITER, IPOPT_TOL = 3000, 1e-9


@dataclass
class Optimum:
    """A time-optimal reel-in, SI (s, m, N, rad), with its verification.

    Attributes
    ----------
    t_reel : float
        Reel-in duration, start to rest, s.
    theta0 : float
        Start angle, rad (the start rate is the mission's).
    amplitude_end, amplitude_worst : float
        Final libration amplitude from theta0 and the worst over theta0 +- angle_error, rad.
    tension_min, tension_max : float
        Least and largest tension from theta0 over the reel-in and the hold, N.
    fastest_exponential_t_reel, fastest_exponential_duration : float
        The fastest exponential design's t_reel (ln R / c) and its flown duration with its
        stop ramp (t_reel + ramp / 2), s.
    status, iterations, success : str, int, bool
        IPOPT's return status, its iterations, and whether it solved.
    time, length, speed, accel, tension : numpy.ndarray
        The profile at the collocation points: s, m, m/s, m/s^2, N (from theta0).
    verification : dict
        :func:`verify`'s results (empty until verified).
    """

    mission: Mission = field(repr=False)
    angle_error: float
    t_reel: float
    theta0: float
    amplitude_end: float
    amplitude_worst: float
    tension_min: float
    tension_max: float
    fastest_exponential_t_reel: float
    fastest_exponential_duration: float
    fastest_exponential_theta0: float
    fastest_exponential_stop_ramp: float
    status: str
    iterations: int
    success: bool
    time: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)
    accel: np.ndarray = field(repr=False)
    tension: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    verification: dict[str, Any] = field(default_factory=dict)

    #: Unit of each numeric key of :meth:`summary`.
    UNITS: ClassVar[dict[str, str]] = {
        "t_reel": "s", "theta0": "rad", "amplitude_end": "rad", "amplitude_worst": "rad",
        "tension_min": "N", "tension_max": "N", "fastest_exponential_t_reel": "s",
        "fastest_exponential_duration": "s", "fastest_exponential_theta0": "rad",
        "fastest_exponential_stop_ramp": "s", "angle_error": "rad", "iterations": "1",
        "speedup": "1", "verification.amplitude_end": "rad",
        "verification.tension_min": "N", "verification.amplitude_difference": "rad",
        "verification.tension_difference": "N", "verification.design_amplitude": "rad",
        "verification.design_tension_min": "N",
    }

    def __repr__(self) -> str:
        """At most 400 characters, the decision first (GO / NO-GO and the duration)."""
        from tetherdyn.files.reprs import dataclass_repr

        head = f"{'GO' if self.go else 'NO-GO'}: t_r={self.t_reel:.4g} s"
        return dataclass_repr(self, head, self.UNITS, first=(
            "amplitude_end", "amplitude_worst", "tension_min", "fastest_exponential_t_reel",
            "status"))

    @property
    def go(self) -> bool:
        """Solved, re-flown in agreement, and the design of the table GO."""
        v = self.verification
        return bool(self.success and v.get("agree") and v.get("design_go"))

    def summary(self) -> dict[str, Any]:
        """The JSON object: every scalar (SI), the verification, ``go`` and ``speedup``
        (the exponential's flown duration over this one)."""
        keys = [k for k in self.UNITS if "." not in k and k not in ("speedup",)]
        out: dict[str, Any] = {k: getattr(self, k) for k in keys}
        out.update(status=self.status, success=self.success,
                   speedup=self.fastest_exponential_duration / self.t_reel,
                   verification=dict(self.verification), go=self.go)
        return out


def _guess(m: Mission, angle_error: float) -> tuple[Any, float, float]:
    """The fastest exponential design (:func:`~.search.fastest`): (Fastest, tau_f, D~)."""
    from .search import fastest

    f = fastest(m, angle_error)
    orbit_rate = scaling.orbital_rate_at_altitude(m.altitude)
    d = f.stop_ramp * orbit_rate
    return f, f.t_reel * orbit_rate + 0.5 * d, d


def _collocation(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Legendre points (with 0) and the collocation matrices C (derivatives), D (end)
    and E (the interpolant at :data:`CHECK_POINTS`), as CasADi's direct-collocation
    example builds them."""
    import casadi as ca

    pts = np.append(0.0, ca.collocation_points(degree, "legendre"))
    n = degree + 1
    c, d, b = np.zeros((n, n)), np.zeros(n), np.zeros((n, CHECK_POINTS.size))
    for j in range(n):
        basis = np.poly1d([1.0])
        for r in range(n):
            if r != j:
                basis *= np.poly1d([1.0, -pts[r]]) / (pts[j] - pts[r])
        d[j] = basis(1.0)
        deriv = np.polyder(basis)
        for r in range(n):
            c[j, r] = deriv(pts[r])
        b[j] = basis(CHECK_POINTS)
    return pts, c, d, b


def _first_guess(fast: Any, m: Mission, tau_f: float, ramp: float, grid: np.ndarray,
                 offsets: np.ndarray) -> np.ndarray:
    """States (2K + 3, len(grid)) of the exponential design on the normalised ``grid``."""
    from scipy.integrate import solve_ivp

    orbit_rate, _, _, ratio = nondimensional(m)
    ct = fast.c_tilde
    law = make_law("exponential", ct, ratio, ramp)
    tau = grid * tau_f
    rows = []
    w0 = m.omega0 / orbit_rate
    for dlt in offsets:
        def rhs(t: float, y: np.ndarray) -> list[float]:
            return [y[1], -2.0 * float(law.log_rate(min(t, law.duration))) * (1.0 + y[1])
                    - 1.5 * math.sin(2.0 * y[0])]

        sol = solve_ivp(rhs, (0.0, tau_f), [fast.theta0 + dlt, w0], t_eval=tau,
                        rtol=1e-9, atol=1e-11)
        rows += [sol.y[0], sol.y[1]]
    t = np.minimum(tau, law.duration)
    rows += [law.length(t), law.rate(t), law.accel(t)]
    return np.array(rows)


def _tension_nd(x: np.ndarray, k: int) -> np.ndarray:
    """T~ of each of the k starts (rows) at the columns of the states ``x``."""
    ell, a = x[2 * k], x[2 * k + 2]
    return np.array([ell * ((x[2 * i + 1] + 1.0) ** 2 - 1.0 + 3.0 * np.cos(x[2 * i]) ** 2)
                     - a for i in range(k)])


def _least_between(res: dict[str, Any], k: int, degree: int = 3) -> float:
    """Least tension of the collocation polynomials at :data:`CHECK_POINTS` of every
    interval, from any start (nondimensional)."""
    emat = _collocation(degree)[3]
    x = res["states"]
    return float(min(_tension_nd(x[:, n * (degree + 1):(n + 1) * (degree + 1)] @ emat,
                                 k).min() for n in range(res["nodes"])))


@dataclass(frozen=True)
class _Problem:
    """The collocation NLP's data: R, the start rate, the energy of the amplitude limit, the
    tension and reel limits (nondimensional; ``lims`` as :func:`optimize` builds it), the
    start offsets flown at once, the intervals and the collocation degree."""

    ratio: float
    w0: float
    e_lim: float
    lims: dict[str, float | None]
    offsets: np.ndarray
    nodes: int
    degree: int = 3


def _problem(pb: _Problem, guess: dict[str, Any], margin: float) -> dict[str, Any]:
    """Build and solve the collocation NLP from ``guess`` (states on the collocation grid,
    jerk, tau_f, theta0), the tension kept ``margin`` above the limit; returns the solution
    (the same keys) and IPOPT's stats."""
    nlp = _Nlp(pb, pb.lims["limit"] + margin, margin)
    nlp.dynamics()
    nlp.ends()
    return nlp.solve(guess)


class _Nlp:
    """One collocation NLP in CasADi's Opti: the variables (the states at the interval
    starts ``xb`` and collocation points ``xc``, the jerk, tau_f and theta0), its
    constraints by step, and its solution on the collocation grid."""

    def __init__(self, pb: _Problem, t_low: float, margin: float) -> None:
        import casadi as ca

        self.ca, self.pb, self.t_low, self.margin = ca, pb, t_low, margin
        k = pb.offsets.size
        self.k, self.nx = k, 2 * k + 3
        self.il, self.iv, self.ia = 2 * k, 2 * k + 1, 2 * k + 2
        self.opti = opti = ca.Opti()
        self.tf, self.th0 = opti.variable(), opti.variable()
        self.xb = opti.variable(self.nx, pb.nodes + 1)
        self.xc = opti.variable(self.nx, pb.nodes * pb.degree)
        self.jerk = opti.variable(1, pb.nodes)
        self.h = self.tf / pb.nodes

    def rhs(self, x: Any, u: Any) -> Any:
        """The k starts' angle equations, then L~' = v, v' = a, a' = u (the jerk)."""
        ell, v, a = x[self.il], x[self.iv], x[self.ia]
        out = []
        for i in range(self.k):
            th, om = x[2 * i], x[2 * i + 1]
            out += [om, -2.0 * (v / ell) * (1.0 + om) - 1.5 * self.ca.sin(2.0 * th)]
        return self.ca.vertcat(*out, v, a, u)

    def path(self, x: Any) -> None:
        """The constraints at one point: every start's tension, the length, the reel."""
        opti, lims, ca = self.opti, self.pb.lims, self.ca
        ell, v, a = x[self.il], x[self.iv], x[self.ia]
        for i in range(self.k):
            th, om = x[2 * i], x[2 * i + 1]
            ten = ell * ((om + 1.0) ** 2 - 1.0 + 3.0 * ca.cos(th) ** 2) - a
            opti.subject_to(ten >= self.t_low)
            if lims["tension_max"] is not None:
                opti.subject_to(ten <= lims["tension_max"] - self.margin)
        opti.subject_to(opti.bounded(1.0 / self.pb.ratio, ell, 1.0))
        opti.subject_to(v <= 0.0)
        if lims["speed"] is not None:
            opti.subject_to(v >= -lims["speed"])
        if lims["accel"] is not None:
            opti.subject_to(opti.bounded(-lims["accel"], a, lims["accel"]))

    def dynamics(self) -> None:
        """Collocation of every interval and continuity between them, the path constraints
        at every point."""
        opti, degree, xb, xc = self.opti, self.pb.degree, self.xb, self.xc
        cmat, dvec = _collocation(degree)[1:3]
        for n in range(self.pb.nodes):
            cols = [xb[:, n]] + [xc[:, n * degree + r] for r in range(degree)]
            for j in range(1, degree + 1):
                xp = sum(cmat[r, j] * cols[r] for r in range(degree + 1))
                opti.subject_to(self.h * self.rhs(cols[j], self.jerk[n]) == xp)
                self.path(cols[j])
            opti.subject_to(xb[:, n + 1] == sum(dvec[r] * cols[r] for r in range(degree + 1)))
            self.path(xb[:, n])
        self.path(xb[:, self.pb.nodes])

    def ends(self) -> None:
        """The starts (theta0 + offsets, the start rate), the end of every start within the
        amplitude limit and taut in the hold, the length from 1 to 1/R, at rest at the end."""
        opti, pb, xb, nodes = self.opti, self.pb, self.xb, self.pb.nodes
        for i in range(self.k):
            opti.subject_to(xb[2 * i, 0] == self.th0 + pb.offsets[i])
            opti.subject_to(xb[2 * i + 1, 0] == pb.w0)
            th, om = xb[2 * i, nodes], xb[2 * i + 1, nodes]
            energy = 0.5 * om**2 + 1.5 * self.ca.sin(th) ** 2
            opti.subject_to(energy <= pb.e_lim * (1.0 - ENERGY_MARGIN))
            opti.subject_to(xb[self.il, nodes] * (2.5 - 2.0 * energy) >= self.t_low)
        opti.subject_to(xb[self.il, 0] == 1.0)
        opti.subject_to(xb[self.il, nodes] == 1.0 / pb.ratio)
        opti.subject_to(xb[self.iv, nodes] == 0.0)
        opti.subject_to(xb[self.ia, nodes] == 0.0)

    def solve(self, guess: dict[str, Any]) -> dict[str, Any]:
        """The bounds and objective (shortest tau_f, a little jerk), IPOPT from ``guess``,
        and the solution on the collocation grid (the debug values if IPOPT fails)."""
        opti, degree, nodes = self.opti, self.pb.degree, self.pb.nodes
        tf, th0, xb, xc, jerk = self.tf, self.th0, self.xb, self.xc, self.jerk
        tau_g = guess["tau_f"]
        opti.subject_to(opti.bounded(0.05 * tau_g, tf, 2.0 * tau_g))
        opti.subject_to(opti.bounded(-0.5 * math.pi, th0, 0.5 * math.pi))
        opti.subject_to(opti.bounded(-JERK_MAX, jerk, JERK_MAX))
        opti.minimize(tf + JERK_WEIGHT * self.h * self.ca.sumsqr(jerk))
        g = guess["states"]
        opti.set_initial(tf, tau_g)
        opti.set_initial(th0, guess["theta0"])
        opti.set_initial(xb, g[:, ::degree + 1])
        opti.set_initial(xc, np.delete(g[:, :-1], np.s_[::degree + 1], axis=1))
        opti.set_initial(jerk, np.clip(guess["jerk"], -JERK_MAX, JERK_MAX))
        opti.solver("ipopt", {"print_time": False, "expand": True},
                    {"max_iter": MAX_ITER, "tol": IPOPT_TOL, "print_level": 0, "sb": "yes"})
        try:
            sol = opti.solve()
            value, stats = sol.value, sol.stats()
        except RuntimeError:
            value, stats = opti.debug.value, opti.stats()
        xbv, xcv = np.atleast_2d(value(xb)), np.atleast_2d(value(xc))
        states = np.empty((self.nx, nodes * (degree + 1) + 1))
        states[:, :-1:degree + 1] = xbv[:, :-1]
        mask = np.ones(states.shape[1], bool)
        mask[::degree + 1] = False
        states[:, mask] = xcv
        states[:, -1] = xbv[:, -1]
        return {"tau_f": float(value(tf)), "theta0": float(value(th0)), "states": states,
                "jerk": np.ravel(value(jerk)), "nodes": nodes,
                "grid": _grid(nodes, degree),
                "status": str(stats.get("return_status", "unknown")),
                "iterations": int(stats.get("iter_count", -1)),
                "success": bool(stats.get("success", False))}


def _grid(nodes: int, degree: int = 3) -> np.ndarray:
    """The collocation grid on [0, 1]: each interval's start and Legendre points, then 1."""
    pts = _collocation(degree)[0]
    return np.append((np.arange(nodes)[:, None] + pts[None, :]).ravel() / nodes, 1.0)


def optimize(m: Mission, angle_error: float = math.radians(1.0), *, nodes: int = NODES
             ) -> Optimum:
    """The time-optimal reel-in of mission ``m`` (see the module docstring), not yet
    verified (:func:`verify`).

    Parameters
    ----------
    m : Mission
        The mission (its law, duration and stop ramp are ignored: the profile is the
        answer); its tension limit, largest tension, reel speed and acceleration limits
        and amplitude limit are the constraints.
    angle_error : float
        Start-angle error the profile must tolerate, rad (the starts theta0 +- it are flown
        too); 0: the nominal start alone.
    nodes : int
        Collocation intervals.

    Returns
    -------
    Optimum
    """
    try:
        import casadi  # noqa: F401
    except ImportError:  # pragma: no cover - the optional dependency
        raise ValueError("optimize needs CasADi: pip install 'tetherdyn[optimize]'") from None
    if not (isinstance(nodes, int) and 8 <= nodes <= 1000):
        raise ValueError(f"nodes must be an integer from 8 to 1000, got {nodes!r}")
    err = float(angle_error)
    if not (math.isfinite(err) and 0.0 <= err < math.radians(20.0)):
        raise ValueError(f"angle error must be from 0 to 20 deg, got {math.degrees(err):g} deg")
    m = check_mission(replace(m, law="exponential", stop_ramp="auto"))
    orbit_rate, _, _, ratio = nondimensional(m)
    m_bar = scaling.reduced_mass(m.mass_a, m.mass_b)
    scale = scaling.tension_scale(m_bar, orbit_rate, m.length_initial)
    v_scale, a_scale = m.length_initial * orbit_rate, m.length_initial * orbit_rate**2
    lims = {"limit": m.tension_limit / scale,
            "tension_max": None if m.tension_max is None else m.tension_max / scale,
            "speed": None if m.reel_speed_max is None else m.reel_speed_max / v_scale,
            "accel": None if m.reel_accel_max is None else m.reel_accel_max / a_scale}
    fast, tau_g, ramp = _guess(m, err)
    offsets = np.array([0.0, -err, err]) if err > 0.0 else np.array([0.0])
    states = _first_guess(fast, m, tau_g, ramp, _grid(nodes), offsets)
    res = {"states": states, "tau_f": tau_g, "theta0": fast.theta0,
           "jerk": np.diff(states[-1, ::4]) / (tau_g / nodes)}
    problem = _Problem(ratio, m.omega0 / orbit_rate, energy_limit(m.amplitude_limit), lims,
                       offsets, nodes)
    margin, iterations = TENSION_MARGIN, 0
    for _ in range(REFINE_ROUNDS):  # again with a wider margin if it dips between points
        res = _problem(problem, res, margin)
        iterations += res["iterations"]
        dip = lims["limit"] + margin - _least_between(res, offsets.size)
        if not res["success"] or dip <= 0.5 * margin:
            break
        margin += 2.0 * dip
    x, k = res["states"], offsets.size
    ell, v, a = x[2 * k], x[2 * k + 1], x[2 * k + 2]
    # the solver's rounding off the constraints (1e-12): one start length, lengths that only
    # shorten to exactly L_f, no positive speed, at rest at the end
    ell = np.minimum.accumulate(np.clip(ell, 1.0 / ratio, 1.0))
    ell[0], ell[-1] = 1.0, 1.0 / ratio
    v = np.minimum(v, 0.0)
    v[-1] = a[-1] = 0.0
    th, om = x[0], x[1]
    ten = ell * ((om + 1.0) ** 2 - 1.0 + 3.0 * np.cos(th) ** 2) - a
    energies = [0.5 * x[2 * i + 1, -1] ** 2 + 1.5 * math.sin(x[2 * i, -1]) ** 2
                for i in range(k)]
    amps = [_amplitude(e) for e in energies]
    hold_t = ell[-1] * _hold_factor(energies[0])
    tau = res["grid"] * res["tau_f"]
    return Optimum(
        mission=m, angle_error=err, t_reel=res["tau_f"] / orbit_rate, theta0=res["theta0"],
        amplitude_end=amps[0], amplitude_worst=max(amps),
        tension_min=float(min(ten.min(), hold_t)) * scale,
        tension_max=float(ten.max()) * scale,
        fastest_exponential_t_reel=fast.t_reel,
        fastest_exponential_duration=fast.t_reel + 0.5 * fast.stop_ramp,
        fastest_exponential_theta0=fast.theta0, fastest_exponential_stop_ramp=fast.stop_ramp,
        status=res["status"], iterations=iterations, success=res["success"],
        time=tau / orbit_rate, length=ell * m.length_initial, speed=v * v_scale,
        accel=a * a_scale, tension=ten * scale, theta=th)


def _amplitude(e: float) -> float:
    """Libration amplitude asin(sqrt(2E/3)) (rad); inf for a spin."""
    return math.asin(math.sqrt(2.0 * e / 3.0)) if e < 1.5 else math.inf


def _hold_factor(e: float) -> float:
    from .bands import hold_tension_factor

    return float(hold_tension_factor(e))


def write_profile(opt: Optimum, path: str | os.PathLike[str]) -> None:
    """The profile as a length table (:mod:`tetherdyn.files.length_table`), atomically:
    ``time_s,length_m,speed_m_s,accel_m_s2,tension_N`` with units and provenance on ``#``
    lines (the start angle, the mission)."""
    from tetherdyn.files.length_table import write_table

    m = opt.mission
    notes = [f"time-optimal reel-in (tetherdyn optimize): t_reel = {opt.t_reel:.6f} s, "
             f"theta0 = {opt.theta0:.9f} rad ({math.degrees(opt.theta0):.6f} deg), "
             f"omega0 = {m.omega0:.9g} rad/s, angle error = {opt.angle_error:.9g} rad",
             f"mission: altitude {m.altitude:g} m, mass_a {m.mass_a:g} kg, mass_b "
             f"{m.mass_b:g} kg, amplitude limit {m.amplitude_limit:.9g} rad, tension limit "
             f"{m.tension_limit:g} N",
             "units: time_s s, length_m m, speed_m_s m/s (dL/dt, < 0 reeling in), "
             "accel_m_s2 m/s^2 (d2L/dt2), tension_N N (from theta0)"]
    write_table(path, [opt.time, opt.length, opt.speed, opt.accel, opt.tension], notes)


def verify(opt: Optimum, path: str | os.PathLike[str]) -> dict[str, Any]:
    """Re-fly the profile written at ``path`` (:func:`write_profile`) with the project's
    integrator and design it; fills and returns ``opt.verification``.

    ``simulate`` flies ``table:path`` at the mission's c~ and R (one orbit's hold, as the
    design's) from theta0; the design flies the same table from the same theta0 with the
    same angle error and an abrupt stop (the table ends at rest: no impulse).
    """
    from tetherdyn.dynamics.trajectory import simulate

    from .design import design

    m = opt.mission
    law = f"table:{os.fspath(path)}"
    orbit_rate, _, ct, ratio = nondimensional(check_mission(replace(m, law=law)))
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), orbit_rate,
                                  m.length_initial)
    hold = scaling.orbital_period(orbit_rate) * orbit_rate if m.hold is None else (
        m.hold * orbit_rate)
    sim = simulate(ct, ratio, opt.theta0, m.omega0 / orbit_rate, law=law, hold=hold)
    amp = math.inf if sim.amplitude is None else float(sim.amplitude)
    d = design(replace(m, law=law, theta0=opt.theta0, stop_ramp=0.0),
               angle_error=opt.angle_error or None)
    da = abs(amp - opt.amplitude_end)
    dt = abs(sim.tension_min * scale - opt.tension_min)
    agree = bool(da <= AGREE_AMPLITUDE and dt <= AGREE_TENSION * scale)
    failed = [k for k, ok in d.checks.items() if not ok]
    opt.verification = {
        "amplitude_end": amp, "tension_min": float(sim.tension_min * scale),
        "amplitude_difference": da, "tension_difference": dt, "agree": agree,
        "design_go": bool(d.go), "design_amplitude": d.amplitude,
        "design_tension_min": d.tension_min, "design_failed_checks": failed,
        "law": law}
    return opt.verification


def exponential_profile(opt: Optimum) -> dict[str, np.ndarray]:
    """The fastest exponential design's series from its theta0 (:func:`tetherdyn.simulate`,
    its stop ramp): ``time`` s, ``length`` m, ``speed`` m/s, ``tension`` N, ``theta`` rad."""
    from tetherdyn.dynamics.trajectory import simulate

    m = opt.mission
    orbit_rate, _, _, ratio = nondimensional(m)
    tau_r = opt.fastest_exponential_t_reel * orbit_rate
    ct = math.log(ratio) / tau_r
    ramp = opt.fastest_exponential_stop_ramp * orbit_rate
    sim = simulate(ct, ratio, opt.fastest_exponential_theta0, m.omega0 / orbit_rate,
                   stop_ramp=ramp, samples_per_unit=200.0)
    law = make_law("exponential", ct, ratio, ramp)
    reel = sim.tau <= law.duration
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), orbit_rate,
                                  m.length_initial)
    tau = sim.tau[reel]
    return {"time": tau / orbit_rate, "length": law.length(tau) * m.length_initial,
            "speed": law.rate(tau) * m.length_initial * orbit_rate,
            "tension": sim.tension[reel] * scale, "theta": sim.theta[reel]}
