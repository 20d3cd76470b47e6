"""Design inputs in layers: preset < config file < flags, merged and parsed to SI, then a
:class:`~tetherdyn.mission.spec.Mission` (used by the ``design`` command and the explorer).

**Flown tethered-satellite missions as starting points for a retrieval design**.

Orbit, masses and tether length are those of the flights (rounded as in their reports).
None of these flights retrieved its tether in this way: the final length (1/10 of the
initial) and the 3 h reel-in are an illustrative retrieval scenario, to be overridden.

Sources:

- TSS-1R (STS-75, 1996): N. H. Stone and C. Bonifazi, "The TSS-1R mission: Overview and
  scientific context", Geophys. Res. Lett. 25(4), 409-412 (1998). Orbiter Columbia about
  1e5 kg, satellite 518 kg, about 300 km altitude; the 20.7 km tether length is the one
  planned: the tether broke at about 19.7 km deployed, so that much was flown.
- SEDS-2 (1994): J. A. Carroll and J. C. Oldson, "Tethers for small satellite applications",
  AIAA/USU Conference on Small Satellites (1995). Delta II second stage about 900 kg, 23 kg
  end mass, 19.8 km tether, about 350 km.
- TiPS (1996): W. Purdy et al., "TiPS: results of a tethered satellite experiment",
  AAS 97-600 (1997). End bodies 37.7 kg and 10.8 kg, 4 km tether, 1022 km.
- YES2 (Foton-M3, 2007): M. Kruijff, E. J. van der Heide and W. J. Ockels, "Data analysis of
  a tethered SpaceMail experiment", J. Spacecraft Rockets 46(6), 1272-1287 (2009). Foton
  about 6500 kg, Fotino capsule about 6 kg, 31.7 km tether, about 280 km.
"""

from __future__ import annotations

from typing import Any

from tetherdyn.core import checks as _checks

from .spec import AUTO, is_auto

#: design inputs: key -> dimension for :func:`tetherdyn.mission.units.parse` (None: a name)
DESIGN_KEYS: dict[str, str | None] = {
    "altitude": "length", "radius": "length", "mass_a": "mass", "mass_b": "mass",
    "length_initial": "length", "length_final": "length", "duration": "time",
    "rate": "frequency", "theta0": "angle", "omega0": "rate", "hold": "time",
    "amplitude_limit": "angle", "tension_limit": "force", "law": None, "name": None,
    "stop_ramp": "time", "tension_max": "force", "reel_speed_max": "speed",
    "reel_accel_max": "acceleration",
}
#: Characters of each unknown key listed in an error before it is cut.
LISTED_NAME_CHARS = 30
#: Largest TOML mission file, bytes (1 MiB): a mission file is a few hundred bytes.
MAX_CONFIG_BYTES = 1 << 20
#: Longest text value in a TOML mission file, characters: a mission's name, or a number
#: with its unit (:data:`tetherdyn.mission.units.MAX_TEXT`).
MAX_CONFIG_TEXT = 256
#: pairs of which a higher layer's one replaces a lower layer's other
EXCLUSIVE = (("duration", "rate"), ("altitude", "radius"))


def _names(keys: list[str]) -> str:
    """The first few of ``keys`` (each shortened), and how many more."""
    from tetherdyn.core.limits import MAX_LISTED_NAMES

    shown = [_checks.shorten(k, LISTED_NAME_CHARS) for k in keys[:MAX_LISTED_NAMES]]
    more = len(keys) - len(shown)
    return ", ".join(shown) + (f" and {more:,} more" if more else "")


def _key_name(where: str, key: str) -> str:
    return "--" + key.replace("_", "-") if where == "flags" else f"{where}: {key}"


def merge_layers(layers: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """Merge the design inputs' layers: preset < config file < flags.

    Unknown keys, contradictions and values of the wrong type are errors naming the layer
    and the key.

    Parameters
    ----------
    layers : list of (str, dict)
        (layer name, key -> value as given), lowest first; the name "flags" makes the
        messages name flags (``--length-final``).

    Returns
    -------
    dict
        Key -> SI value (m, kg, s, 1/s, rad, rad/s, N; names as text).

    Examples
    --------
    >>> merge_layers([("preset tss-1r", {"duration": "3 h", "altitude": "300 km"}),
    ...               ("flags", {"rate": "2e-4 1/s"})])
    {'altitude': 300000.0, 'rate': 0.0002}
    """
    from tetherdyn.mission import units

    merged: dict[str, Any] = {}
    for where, layer in layers:
        unknown = sorted(str(k) for k in set(layer) - set(DESIGN_KEYS))
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {_names(unknown)}; allowed: "
                             f"{', '.join(DESIGN_KEYS)}")
        for a, b in EXCLUSIVE:
            if a in layer and b in layer:
                raise ValueError(f"{where}: give {a} or {b}, not both")
            for x, y in ((a, b), (b, a)):
                if x in layer:
                    merged.pop(y, None)
        for key, value in layer.items():
            dim, name = DESIGN_KEYS[key], _key_name(where, key)
            if key == "stop_ramp" and is_auto(value):
                merged[key] = AUTO
            elif dim is not None:
                merged[key] = units.parse(value, dim, name)
            elif isinstance(value, str):
                merged[key] = value
            else:
                raise TypeError(f"{name} must be a string, got {units._kind(value)} "
                                f"{units._show(value)}")
    return merged


def mission_from(values: dict[str, Any]) -> Any:
    """The :class:`~tetherdyn.mission.spec.Mission` of merged inputs (an orbit radius
    becomes its altitude).

    Parameters
    ----------
    values : dict
        Key -> value (SI numbers or strings with units), as :func:`merge_layers` gives.

    Returns
    -------
    Mission

    Raises
    ------
    ValueError
        A required input missing (the message names the flags).

    Examples
    --------
    >>> m = mission_from({"radius": "6678.137 km", "mass_a": 1e5, "mass_b": 500.0,
    ...                   "length_initial": 20e3, "length_final": 2e3, "duration": 3600.0})
    >>> round(m.altitude, 6)
    300000.0
    """
    from tetherdyn.core import scaling
    from tetherdyn.mission import units
    from tetherdyn.mission.spec import Mission

    si: dict[str, Any] = {}
    for key, dim in DESIGN_KEYS.items():
        if key in values:
            flag = "--" + key.replace("_", "-")
            if key == "stop_ramp" and is_auto(values[key]):
                si[key] = AUTO
            elif dim is None:
                if not isinstance(values[key], str):
                    raise TypeError(f"{flag} must be a string, got {values[key]!r}")
                si[key] = values[key]
            else:
                si[key] = units.parse(values[key], dim, flag)
    if "radius" in si:
        si["altitude"] = si.pop("radius") - scaling.R_EARTH
    missing = [k for k in ("altitude", "mass_a", "mass_b", "length_initial", "length_final")
               if k not in si]
    if missing:
        raise ValueError("missing " + ", ".join("--" + k.replace("_", "-") for k in missing)
                         + " (or give them with --preset / --config)")
    return Mission(**si)


def read_config(path: str) -> dict[str, Any]:
    """The flat table of a TOML mission file; every reading problem is one ValueError
    naming ``--config`` and the file.

    The file is UTF-8, with or without a byte-order mark, a regular file of at most
    :data:`MAX_CONFIG_BYTES`, and its text values at most :data:`MAX_CONFIG_TEXT`
    characters long (a mission name, a value with its unit).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "m.toml")
    ...     with open(path, "wb") as fh:
    ...         _ = fh.write(b'\\xef\\xbb\\xbfname = "TSS"\\naltitude = "300 km"\\n')
    ...     read_config(path)
    {'name': 'TSS', 'altitude': '300 km'}
    """
    import tomllib

    where = f"--config {path!r}"
    try:
        data = _read_capped(path, where)
        text = data.decode("utf-8-sig")  # a byte-order mark is no statement
        table = tomllib.loads(text)
    except OSError as exc:
        raise ValueError(f"{where}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{where} is not valid TOML: {exc}") from None
    except RecursionError:
        raise ValueError(f"{where} nests arrays or tables too deeply to "
                         "read (a mission file is one flat table)") from None
    except (UnicodeDecodeError, MemoryError) as exc:
        raise ValueError(f"{where} cannot be read as TOML "
                         f"({type(exc).__name__})") from None
    if not isinstance(table, dict):  # pragma: no cover - tomllib gives a dict
        raise ValueError(f"{where} is not a TOML table")
    for key, value in table.items():
        if isinstance(value, str) and len(value) > MAX_CONFIG_TEXT:
            raise ValueError(f"{where}: {_checks.shorten(key, LISTED_NAME_CHARS)} is "
                             f"{len(value):,} characters long, more than the "
                             f"{MAX_CONFIG_TEXT:,} a mission input may be")
    return table


def _read_capped(path: str, where: str) -> bytes:
    """The bytes of the regular file ``path``, refused past :data:`MAX_CONFIG_BYTES` (read
    no further: ``/dev/zero`` or a FIFO never hangs or fills the memory)."""
    import os
    import stat

    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO: no wait
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError(f"{where} is not a regular file")
        parts, size = [], 0
        while size <= MAX_CONFIG_BYTES:  # up to one byte past the cap (reads may be short)
            part = os.read(fd, MAX_CONFIG_BYTES + 1 - size)
            if not part:
                break
            parts.append(part)
            size += len(part)
        data = b"".join(parts)
    finally:
        os.close(fd)
    if len(data) > MAX_CONFIG_BYTES:
        raise ValueError(f"{where} is larger than {MAX_CONFIG_BYTES:,} bytes "
                         f"({MAX_CONFIG_BYTES / 2**20:g} MiB); a "
                         "mission file is a few lines")
    return data


def design_layers(preset: str | None = None, config: str | None = None,
                  flags: dict[str, Any] | None = None) -> list[tuple[str, dict[str, Any]]]:
    """The input layers of a design, lowest first: a preset < a TOML file < flags, each as
    (where, {key: value}); merge them with :func:`merge_layers`.

    Parameters
    ----------
    preset
        A name of :data:`tetherdyn.mission.config.PRESETS`, or None.
    config
        The path of a TOML file of :data:`DESIGN_KEYS`, or None.
    flags
        Keys of :data:`DESIGN_KEYS` given on the command line (None values are left out).
    """
    from tetherdyn.mission.config import preset as get_preset

    layers: list[tuple[str, dict[str, Any]]] = []
    if preset is not None:
        layers.append((f"preset {preset}", get_preset(preset)))
    if config is not None:
        layers.append((f"config {config}", read_config(config)))
    layers.append(("flags", {k: v for k, v in (flags or {}).items() if v is not None}))
    return layers


# ---- presets: flown missions as starting points --------------------------------------
#: The preset values that no flight gives: no mission retrieved its tether like this, so the
#: final length (L_i / 10) and the 3 h reel-in are assumed for an example retrieval. Every
#: other value (orbit, masses, initial length) is the flight's, from its ``source``.
ASSUMED_KEYS: tuple[str, ...] = ("length_final", "duration")
#: What the ``from`` of a flown and of an assumed value says.
FROM_SOURCE, FROM_ASSUMED = "source", "assumed"

#: What was planned and what was flown, where they differ: preset -> key -> the note shown
#: beside the value (the preset keeps the planned value, the design's input).
FLOWN_NOTES: dict[str, dict[str, str]] = {
    "tss-1r": {"length_initial": "planned; ~19.7 km flown"},  # the tether broke
}

PRESETS: dict[str, dict[str, Any]] = {
    "tss-1r": {"altitude": "300 km", "mass_a": "1e5 kg", "mass_b": "518 kg",
               "length_initial": "20.7 km", "length_final": "2.07 km", "duration": "3 h",
               "source": "Stone & Bonifazi, GRL 25(4) 1998"},
    "seds-2": {"altitude": "350 km", "mass_a": "900 kg", "mass_b": "23 kg",
               "length_initial": "19.8 km", "length_final": "1.98 km", "duration": "3 h",
               "source": "Carroll & Oldson, AIAA/USU SmallSat 1995"},
    "tips": {"altitude": "1022 km", "mass_a": "37.7 kg", "mass_b": "10.8 kg",
             "length_initial": "4 km", "length_final": "0.4 km", "duration": "3 h",
             "source": "Purdy et al., AAS 97-600, 1997"},
    "yes2": {"altitude": "280 km", "mass_a": "6500 kg", "mass_b": "6 kg",
             "length_initial": "31.7 km", "length_final": "3.17 km", "duration": "3 h",
             "source": "Kruijff, van der Heide & Ockels, JSR 46(6) 2009"},
}


def preset(name: str) -> dict[str, Any]:
    """The inputs of a preset (without its source), for the design layer to parse.

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`, any case.

    Returns
    -------
    dict
        Key -> value with its unit, as text.

    Raises
    ------
    ValueError
        An unknown preset (the message lists the known ones).

    Examples
    --------
    >>> preset("TSS-1R")["length_final"]
    '2.07 km'
    """
    key = name.lower()
    if key not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(PRESETS)} "
                         "(--preset list shows them)")
    return {k: v for k, v in PRESETS[key].items() if k != "source"}


def provenance(name: str) -> dict[str, str]:
    """Where each value of a preset comes from: ``"source"`` (the flight's publication) or
    ``"assumed"`` (the example retrieval, :data:`ASSUMED_KEYS`).

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`, any case.

    Returns
    -------
    dict
        Key -> ``"source"`` or ``"assumed"``.

    Examples
    --------
    >>> provenance("tss-1r")["length_final"], provenance("tss-1r")["length_initial"]
    ('assumed', 'source')
    """
    return {k: FROM_ASSUMED if k in ASSUMED_KEYS else FROM_SOURCE for k in preset(name)}
