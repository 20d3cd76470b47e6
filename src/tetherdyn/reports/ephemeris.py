"""``design --epoch T --ephemeris FILE.oem``: both end bodies of the retrieval as a CCSDS
Orbit Ephemeris Message (OEM 2.0, KVN), in an inertial frame, for other tools to read.

The planar dumbbell's state, put in space: the centre of mass on the design's circular
orbit (radius r0, rate Omega) in the plane of ``inclination`` and ``raan``, its argument of
latitude ``u0`` at the epoch; the tether from body b to body a at the angle theta from the
local vertical (positive toward the orbital motion) in that plane, a at (m_b / M) L above
the centre of mass, b at (m_a / M) L below, so the bodies are exactly the tether length
apart. Velocities are exact: the law's reel speed and the trajectory's theta'. Frame
EME2000 (``CENTER_NAME = EARTH``, ``TIME_SYSTEM = UTC``), positions in km, velocities in
km/s, one segment per body.
"""

from __future__ import annotations

import datetime as dt
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn import __version__
from tetherdyn.files.atomic import atomic_path
from tetherdyn.files.checks import check_output

#: The inertial frame of the file, and the defaults of the orbit's orientation (rad).
REF_FRAME = "EME2000"
DEFAULT_INCLINATION, DEFAULT_RAAN = math.radians(28.5), 0.0
#: The two bodies: segment object name and id.
BODIES = {"a": ("TETHER END A", "TETHERDYN-A"), "b": ("TETHER END B", "TETHERDYN-B")}


def parse_epoch(text: str) -> dt.datetime:
    """An ISO 8601 UTC time (``2026-03-01T00:00:00Z``; no zone: UTC) as an aware datetime.

    >>> parse_epoch("2026-03-01T00:00:00Z").isoformat()
    '2026-03-01T00:00:00+00:00'
    """
    try:
        t = dt.datetime.fromisoformat(str(text).strip().replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"--epoch {text!r} is not an ISO 8601 time, e.g. "
                         "2026-03-01T00:00:00Z") from None
    return t.replace(tzinfo=dt.UTC) if t.tzinfo is None else t.astimezone(dt.UTC)


def body_states(d: Any, inclination: float = DEFAULT_INCLINATION, raan: float = DEFAULT_RAAN,
                u0: float = 0.0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time since the epoch (s) and each body's inertial state (n, 6): x, y, z (m) and
    vx, vy, vz (m/s), for design ``d`` (repeated instants dropped).

    Examples
    --------
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> t, s = body_states(design(m))
    >>> gap = np.linalg.norm(s["a"][:, :3] - s["b"][:, :3], axis=1)
    >>> round(float(gap[0]), 6), round(float(gap[-1]), 6)
    (20000.0, 2000.0)
    """
    from .commands import command_table

    table = command_table(d)
    t = table["time_s"]
    keep = np.concatenate([[True], np.diff(t) > 0])  # an OEM's epochs increase
    sim = d.simulation
    omega = d.orbit_rate
    r0 = _radius(d)
    t, length, speed = t[keep], table["length_m"][keep], table["speed_m_s"][keep]
    theta = np.asarray(sim.theta, float)[keep]
    theta_dot = np.asarray(sim.omega, float)[keep] * omega
    u = u0 + omega * t
    er = np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], axis=1)
    et = np.stack([-np.sin(u), np.cos(u), np.zeros_like(u)], axis=1)
    e = np.cos(theta)[:, None] * er + np.sin(theta)[:, None] * et
    de = (theta_dot + omega)[:, None] * (-np.sin(theta)[:, None] * er
                                        + np.cos(theta)[:, None] * et)
    r_cm, v_cm = r0 * er, r0 * omega * et
    ma, mb = d.mission.mass_a, d.mission.mass_b
    rot = _rotation(inclination, raan)
    out = {}
    for key, share in (("a", mb / (ma + mb)), ("b", -ma / (ma + mb))):
        r = r_cm + share * length[:, None] * e
        v = v_cm + share * (speed[:, None] * e + length[:, None] * de)
        out[key] = np.concatenate([r @ rot.T, v @ rot.T], axis=1)
    return t, out


def _radius(d: Any) -> float:
    """The circular orbit's radius, m, from its rate: r0 = (mu / Omega^2)^(1/3)."""
    from tetherdyn.core.scaling import MU_EARTH

    return float((MU_EARTH / d.orbit_rate**2) ** (1.0 / 3.0))


def _rotation(inclination: float, raan: float) -> np.ndarray:
    """From the orbital plane (x to the ascending node) to the inertial frame."""
    ci, si, co, so = math.cos(inclination), math.sin(inclination), math.cos(raan), math.sin(raan)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ci, -si], [0.0, si, ci]])
    rz = np.array([[co, -so, 0.0], [so, co, 0.0], [0.0, 0.0, 1.0]])
    return rz @ rx


def write_oem(d: Any, path: str | os.PathLike[str], epoch: str, *,
              inclination: float = DEFAULT_INCLINATION, raan: float = DEFAULT_RAAN,
              force: bool = False) -> Path:
    """Write both bodies' ephemerides of design ``d`` as a CCSDS OEM 2.0 (KVN) file.

    Parameters
    ----------
    d : Design
        The design (the plan flown).
    path : str or os.PathLike
        A ``.oem`` file; an existing one only with ``force``.
    epoch : str
        The start of the reel-in, ISO 8601 UTC (``2026-03-01T00:00:00Z``).
    inclination, raan : float
        The orbit's inclination and right ascension of the ascending node, rad; the centre
        of mass is at the ascending node at the epoch.
    force : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    p = check_output(path, (".oem",), force=force)
    t0 = parse_epoch(epoch)
    t, states = body_states(d, inclination, raan)

    def stamp(seconds: float) -> str:
        return (t0 + dt.timedelta(seconds=float(seconds))).strftime("%Y-%m-%dT%H:%M:%S.%f")

    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%M:%S")
    lines = ["CCSDS_OEM_VERS = 2.0", f"CREATION_DATE = {now}",
             f"ORIGINATOR = tetherdyn {__version__}", ""]
    for key, (name, ident) in BODIES.items():
        lines += ["META_START", f"OBJECT_NAME = {name}", f"OBJECT_ID = {ident}",
                  "CENTER_NAME = EARTH", f"REF_FRAME = {REF_FRAME}", "TIME_SYSTEM = UTC",
                  f"START_TIME = {stamp(t[0])}", f"STOP_TIME = {stamp(t[-1])}", "META_STOP",
                  "", f"COMMENT planar dumbbell, tetherdyn {__version__}: {d.mission.law} "
                  f"reel-in from {d.mission.length_initial:g} m to {d.mission.length_final:g} m;"
                  f" inclination {math.degrees(inclination):.6g} deg, RAAN "
                  f"{math.degrees(raan):.6g} deg; km and km/s"]
        for k in range(t.size):
            x = states[key][k] / 1e3
            lines.append(stamp(t[k]) + " " + " ".join(f"{v:.9e}" for v in x))
        lines.append("")
    with atomic_path(p) as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    return p


def czml_document(d: Any, epoch: str, *, inclination: float = DEFAULT_INCLINATION,
                  raan: float = DEFAULT_RAAN) -> list[dict[str, Any]]:
    """The same ephemerides as CZML packets: the document (its clock over the retrieval),
    each end body (an inertial position sampled in time, m, Lagrange-interpolated) and the
    tether, a polyline between the two, so that Cesium animates the retrieval in 3-D.

    Examples
    --------
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> doc = czml_document(design(m), "2026-03-01T00:00:00Z")
    >>> [p["id"] for p in doc], doc[3]["polyline"]["positions"]["references"]
    (['document', 'tether-end-a', 'tether-end-b', 'tether'], ['tether-end-a#position', \
'tether-end-b#position'])
    """
    t0 = parse_epoch(epoch)
    t, states = body_states(d, inclination, raan)

    def iso(seconds: float) -> str:
        return (t0 + dt.timedelta(seconds=float(seconds))).strftime("%Y-%m-%dT%H:%M:%S.%fZ")

    interval = f"{iso(t[0])}/{iso(t[-1])}"
    speed = max(1.0, float(t[-1] - t[0]) / 60.0)  # the whole retrieval in about a minute
    packets: list[dict[str, Any]] = [{
        "id": "document", "name": f"tetherdyn {__version__}: {d.mission.name or 'retrieval'}",
        "version": "1.0",
        "clock": {"interval": interval, "currentTime": iso(t[0]), "multiplier": speed,
                  "range": "LOOP_STOP", "step": "SYSTEM_CLOCK_MULTIPLIER"}}]
    colours = {"a": [0, 114, 178, 255], "b": [230, 159, 0, 255]}
    for key, (name, _) in BODIES.items():
        samples = np.column_stack([t - t[0], states[key][:, :3]]).ravel()
        packets.append({
            "id": f"tether-end-{key}", "name": name.title(), "availability": interval,
            "position": {"epoch": iso(t[0]), "referenceFrame": "INERTIAL",
                         "interpolationAlgorithm": "LAGRANGE", "interpolationDegree": 5,
                         "cartesian": [float(v) for v in samples]},
            "point": {"pixelSize": 8, "color": {"rgba": colours[key]}}})
    packets.append({
        "id": "tether", "name": "Tether", "availability": interval,
        "polyline": {"positions": {"references": ["tether-end-a#position",
                                                  "tether-end-b#position"]},
                     "width": 2, "material": {"solidColor": {"color": {
                         "rgba": [40, 40, 40, 255]}}}}})
    return packets


def write_czml(d: Any, path: str | os.PathLike[str], epoch: str, *,
               inclination: float = DEFAULT_INCLINATION, raan: float = DEFAULT_RAAN,
               force: bool = False) -> Path:
    """Write :func:`czml_document` to a ``.czml`` file (JSON), atomically.

    Parameters
    ----------
    d : Design
        The design (the plan flown).
    path : str or os.PathLike
        A ``.czml`` file; an existing one only with ``force``.
    epoch : str
        The start of the reel-in, ISO 8601 UTC.
    inclination, raan : float
        The orbit's orientation, rad (as for :func:`write_oem`).
    force : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import json

    p = check_output(path, (".czml",), force=force)
    doc = czml_document(d, epoch, inclination=inclination, raan=raan)
    with atomic_path(p) as tmp:
        tmp.write_text(json.dumps(doc, allow_nan=False), encoding="utf-8")
    return p
