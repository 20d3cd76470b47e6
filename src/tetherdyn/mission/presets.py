"""Flown tethered-satellite missions as starting points for a retrieval design.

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
