"""The Dask worker plugin that compiles (or loads from cache) the kernels once per worker.

Kept apart so that importing the sweep engine does not import ``distributed``.
"""

from __future__ import annotations

from typing import Any

from distributed import WorkerPlugin


class WarmUp(WorkerPlugin):
    """Run :func:`tetherdyn.maps.block.warm_up` when a worker starts (also on restarted ones)."""

    name = "tetherdyn-warm-up"

    def setup(self, worker: Any) -> None:
        from .block import warm_up

        warm_up()
