"""Reports: the figures job (:mod:`.figures`) and the design report (:mod:`.design_report`;
its page model and sections :mod:`.report_page`, the HTML :mod:`.rendering`)."""

from __future__ import annotations

_LAZY = {"make_figures": "figures", "write_report": "design_report"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = list(_LAZY)
