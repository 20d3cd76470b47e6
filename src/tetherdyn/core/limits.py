"""Every bound on inputs and every cap on work, in one place (docs/guide/usage.md, "Limits").

Inputs outside a physical range are refused with the range in the message (checked by
:mod:`tetherdyn.core.checks`); work beyond a cap is refused before it starts, with the estimate
in the message and the way to raise the cap (``--max-steps N`` on the command line,
``max_steps=`` in the Python API). Each constant carries the reason for its value.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

# --------------------------------------------------------------------------- physical ranges

#: Largest |theta'(0)| (nondimensional, in orbital rates): E ~ 5000, thousands of times past
#: the separatrix E = 3/2; no tether manoeuvre starts spinning that fast.
MAX_OMEGA0 = 100.0
#: Largest |theta0| (rad): one full turn either way; the dumbbell repeats every pi.
MAX_ANGLE = 2.0 * math.pi
#: Smallest and largest length ratio R = L_i / L_f (deployment < 1 < retrieval).
MIN_RATIO, MAX_RATIO = 1e-9, 1e9
#: Largest |c~| = |c| / Omega: a reel-in a thousand times faster than the orbital rate is
#: outside the model (the tether's own dynamics would dominate).
MAX_RATE = 1e3
#: Longest nondimensional time span (reel-in tau_r = ln R / |c~|, or a hold): 1e10 is
#: ~1.6e9 orbits; beyond it step counts overflow the compiled integrators.
MAX_TAU = 1e10
#: Lowest orbit altitude (m): below ~100 km the atmosphere ends any orbit.
MIN_ALTITUDE = 100e3
#: Highest orbit altitude (m): the Moon's distance; beyond it Earth's gravity alone (the
#: model's) no longer governs the orbit.
MAX_ALTITUDE = 3.8e8
#: Shortest tether length (m): a centimetre; shorter is not a tether.
MIN_LENGTH = 1e-2
#: Longest initial tether against the orbit (perigee) radius: the dumbbell keeps gravity to
#: first order in L/r (errors ~ (L/r)^2, 1 % at this bound) and the two-mass models' frame
#: angles assume a tether short against the orbit; one bound for `design` and `validate`.
MAX_LENGTH_OVER_RADIUS = 0.1
#: Lightest and heaviest end mass (kg): a gram to a million tonnes (~2,000 ISS).
MIN_MASS, MAX_MASS = 1e-3, 1e9
#: Largest eccentricity of `validate`'s orbit: above 0.9 the perigee pass is a few percent
#: of the orbit and the step count explodes.
MAX_ECCENTRICITY = 0.9
#: Range of the elastic tether's axial stiffness EA (N): from a rubber band (strain ~ 1 at
#: the usual 10-100 N tension) to a steel bar.
MIN_STIFFNESS, MAX_STIFFNESS = 1e2, 1e12
#: Largest elastic-tether damping D (N s/m): D / m_bar far beyond any tether's.
MAX_DAMPING = 1e8

# --------------------------------------------------------------------------- sizes

#: Points of one grid axis (--c-points, --theta0-points, figures --grid): 8 MB of values.
MAX_AXIS_POINTS = 1_000_000
#: Default points of each map axis (--c-points, --theta0-points): 400 x 400 resolves the
#: note's Fig. 6 bands in a few seconds.
MAP_AXIS_POINTS = 400
#: Default theta0 range of a map (rad): the whole upper half, -pi/2 to pi/2 (the model is
#: pi-periodic in theta, so this is every start).
MAP_THETA0_RANGE = (-math.pi / 2.0, math.pi / 2.0)
#: Values of a swept parameter (--ratio / --omega0 lists and A:B:N): one map each.
MAX_SWEEP_VALUES = 10_000
#: Cells of one map or sweep: 1e10 (a 100,000 x 100,000 map); stores beyond are not sane.
MAX_CELLS = 10**10
#: Chunks of one map or sweep: each is a task and five files of a Zarr store (a
#: 10,000 x 10,000 map has 25,000 of the default 8 x 512).
MAX_CHUNKS = 100_000
#: Cells of one chunk: a chunk is computed in memory (~64 B a cell).
MAX_CHUNK_CELLS = 1 << 22
#: Longest returned time series (points): 5 arrays of 80 MB; longer runs are sampled
#: more sparsely to stay within it.
MAX_SERIES_SAMPLES = 10_000_000
#: Local threads (--threads) and worker processes (--workers): far above this machine's
#: cores, below what exhausts its memory.
MAX_THREADS = 256
MAX_LOCAL_WORKERS = 64
#: Longest list of names in an error message (unknown keys): the rest are counted.
MAX_LISTED_NAMES = 5

# --------------------------------------------------------------------------- work caps

#: `simulate` (and each trajectory of `design`, `figures`): DOP853 steps, ~0.3 ms each
#: here, so the cap is about a minute.
SIMULATE_MAX_STEPS = 200_000
#: `map` / `sweep`: estimated fast-pass cell-steps (cells x steps per cell), done at ~5e7
#: a second on two cores here (docs/performance.md's 10,000 x 10,000 map, 1.5e10, took 322 s), so
#: the cap is about seven minutes.
MAP_MAX_STEPS = 20_000_000_000
#: `validate`: DOP853 steps of the higher-fidelity model, ~0.2 ms each, about a minute.
VALIDATE_MAX_STEPS = 300_000

#: Default density of a returned time series, points per unit tau: ~70 per small libration
#: (period 2 pi / sqrt 3 = 3.6), enough to draw it; the tension extremes are exact anyway.
SAMPLES_PER_UNIT = 20.0

#: Estimated DOP853 steps per unit tau of a librating trajectory (measured: 6.7 at rtol
#: 1e-10), and per radian turned by a spinning one (measured: 0.8 for a fast spin to 3.6
#: for a slow one; 4 errs high).
STEPS_PER_TAU = 10.0
STEPS_PER_RADIAN = 4.0
#: Right-hand-side evaluations of one step of each scipy method (to count steps at run
#: time from evaluations); Radau and LSODA vary, counted low (the cap comes sooner).
EVALS_PER_STEP = {"DOP853": 12, "RK45": 6, "Radau": 4, "LSODA": 2}
#: Estimated DOP853 steps of the inertial model per orbit (measured ~90 on a circular
#: orbit with a librating tether), grown by (1 - e)^-3 on an elliptic one (measured), and
#: per radian the tether turns (measured ~2.2 at its rtol 1e-12; 4 errs high).
VALIDATE_STEPS_PER_ORBIT = 100.0
VALIDATE_STEPS_PER_RADIAN = 4.0
#: DOP853 steps per axial oscillation of an elastic tether (measured 2-10 over
#: EA = 1e5 .. 1e9 N), and per damping time m_bar / D (explicit stability, ~1/3).
ELASTIC_STEPS_PER_AXIAL_CYCLE = 4.0
ELASTIC_STEPS_PER_DAMPING_TIME = 0.35
#: Right-hand-side evaluations between two progress reports of a :class:`Budget` (a power
#: of two: a cheap modulo; a few hundred steps, so the callback costs nothing).
PROGRESS_EVERY = 4096


class WorkLimitError(ValueError):
    """Work beyond a cap: the message gives the estimate and how to raise the cap.

    Parameters
    ----------
    message : str
        The estimate or the count reached, the cap, and how to raise it.

    A :class:`ValueError`, so the CLI reports it as bad input (exit code 2).

    Examples
    --------
    >>> from tetherdyn.core.limits import WorkLimitError
    >>> issubclass(WorkLimitError, ValueError)
    True
    """


def refuse(what: str, estimate: float, cap: float, unit: str = "steps") -> None:
    """Raise :class:`WorkLimitError` if ``estimate`` exceeds ``cap`` (None: no cap).

    Parameters
    ----------
    what : str
        The run, for the message.
    estimate : float
        The work it needs, in ``unit``.
    cap : float or None
        The cap, in ``unit``.
    unit : str
        The unit of work (integrator steps by default).

    Returns
    -------
    None

    Examples
    --------
    >>> from tetherdyn.core.limits import refuse
    >>> refuse("a map", 10.0, 100.0)
    >>> refuse("a map", 1e9, 100.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tetherdyn.core.limits.WorkLimitError: a map needs about 1e+09 steps, more than ...
    """
    if cap is not None and not estimate <= cap:
        raise WorkLimitError(
            f"{what} needs about {estimate:.3g} {unit}, more than the cap of {cap:.3g}; "
            f"raise it with --max-steps N (max_steps= in Python) if you mean it")


class Budget:
    """Counts right-hand-side evaluations of a run, stops it past its cap of steps and
    reports progress (``progress(done, total)`` in units of tau) now and then.

    Parameters
    ----------
    what : str
        The run, for the message.
    max_steps : float or None
        Cap on integrator steps (None: no cap).
    method : str
        The solve_ivp method (sets the evaluations per step).
    span : float
        The run's duration in tau (nondimensional), for progress.
    progress : callable, optional
        ``progress(done, total)``, tau done and the span.
    scale : float
        Factor from the solver's time to tau.
    hint : callable, optional
        ``hint(y)`` -> str, added to the message when the cap stops the run.

    Examples
    --------
    >>> from tetherdyn.core.limits import Budget
    >>> b = Budget("a run", None, "DOP853", 1.0)
    >>> f = b.wrap(lambda t, y: -y)
    >>> f(0.0, 1.0), b.evals
    (-1.0, 1)
    """

    def __init__(self, what: str, max_steps: float | None, method: str, span: float,
                 progress: Any = None, scale: float = 1.0,
                 hint: Callable[[Any], str] | None = None) -> None:
        self.what, self.max_steps, self.span = what, max_steps, span
        self.progress, self.scale, self.hint = progress, scale, hint
        self.per_step = EVALS_PER_STEP.get(method, 1)
        self.evals = 0

    def wrap(self, fun: Callable[[float, Any], Any]) -> Callable[[float, Any], Any]:
        """``fun`` counted against the cap (a :class:`WorkLimitError` past it).

        Parameters
        ----------
        fun : callable
            ``fun(t, y)``, the solver's right-hand side.

        Returns
        -------
        callable
            The same function, counting its calls against the cap.

        Examples
        --------
        >>> from tetherdyn.core.limits import Budget
        >>> f = Budget("a run", 1, "DOP853", 1.0).wrap(lambda t, y: -y)
        >>> [f(0.0, 1.0) for _ in range(12)][-1]  # DOP853: 12 evaluations a step
        -1.0
        """
        def counted(t: float, y: Any) -> Any:
            self.evals += 1
            if self.max_steps is not None and self.evals > self.max_steps * self.per_step:
                extra = f" ({self.hint(y)})" if self.hint is not None else ""
                raise WorkLimitError(
                    f"{self.what} stopped after {self.evals // self.per_step:,} steps at "
                    f"tau = {t * self.scale:.4g} of {self.span:.4g}, the cap of "
                    f"{self.max_steps:.3g}{extra}; raise it with --max-steps N (max_steps= "
                    "in Python) if you mean it")
            if self.progress is not None and self.evals % PROGRESS_EVERY == 0:
                self.progress(int(t * self.scale), max(1, math.ceil(self.span)))
            return fun(t, y)

        return counted


def check_cap(name: str, value: object) -> float | None:
    """A ``max_steps`` value: None (no cap) or a number >= 1.

    Parameters
    ----------
    name : str
        The option, for the message.
    value : object
        None or a number of steps.

    Returns
    -------
    float or None
        The cap.

    Examples
    --------
    >>> from tetherdyn.core.limits import check_cap
    >>> check_cap("max_steps", 1e6), check_cap("max_steps", None)
    (1000000.0, None)
    >>> check_cap("max_steps", 10**400)
    Traceback (most recent call last):
    ...
    ValueError: max_steps must be a number >= 1 of at most ~1.8e308 (None for no cap), got \
an integer of 401 digits
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 1:
        raise ValueError(f"{name} must be a number >= 1, got {value!r}")
    try:
        return float(value)
    except OverflowError:  # an integer beyond a float (~1.8e308): no cap means None
        raise ValueError(f"{name} must be a number >= 1 of at most ~1.8e308 (None for no "
                         f"cap), got an integer of {len(str(abs(value)))} digits") from None
