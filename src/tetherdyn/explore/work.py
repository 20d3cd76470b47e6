"""The explorer's workers: the server's heavy work, bounded and cancellable.

Two daemon threads serve every session: :data:`MAPS` computes live maps (one at a time; a
map uses all cores itself), :data:`CELLS` runs a clicked cell's ``simulate`` and the
designer. Neither runs on the server's event loop, so a slow job never holds up another
visitor's page, and Ctrl-C never waits for one.

Each session (an owner) has at most one job waiting per worker: a newer one replaces the
waiting one, which never starts. A running job is superseded through its generation: the
job's check (:func:`check`, called between chunks of a map and now and then during
``simulate``) raises :class:`Superseded` once the session has moved on (a newer request,
or the page closed), and the job ends there.

No web library is imported here.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Hashable
from typing import Any

#: Estimated cell-steps of one live map (:func:`tetherdyn.maps.inputs.work_steps`), ~30 s
#: of both cores here at ~5e7 a second: a 1000 x 1000 map at R = 10 is 1.2e8 (energy) or
#: 3.2e8 (sign-change, hold 40), at R = 1e9 1.0e9; a slower reel or a longer hold beyond it
#: is refused in the page with the estimate.
LIVE_MAX_STEPS = 1.5e9
#: Estimated cell-steps of a first map computed while its page is built, on the event loop
#: (the default 200 x 200 map at R = 10 is 3.7e6, ~0.15 s here); a larger one goes to
#: :data:`MAPS` and shows once the page is.
FIRST_MAP_STEPS = 5e6
#: Cell-tau of one controlled live map (:func:`tetherdyn.explore.inputs.control_work`): a
#: tension law flies ~5e4 cell-tau a second here on two cores (the default 200 x 200 map at
#: R = 10, 1e6 cell-tau with its hold, ~20 s, shown as its rows come in), rate damping ~2e5.
CONTROL_MAX_TAU = 1.5e6
#: Seconds between the partial pictures of a controlled map that is filling in.
PARTIAL_EVERY_S = 1.0
#: DOP853 steps of one clicked cell's ``simulate`` (~0.08 ms each here, so ~4 s: a hold
#: shown of ~4,500 tau at R = 10).
CELL_MAX_STEPS = 50_000


class Superseded(Exception):
    """A job's session has moved on: the job stops (nothing is shown).

    Examples
    --------
    >>> from tetherdyn.explore.work import Superseded
    >>> issubclass(Superseded, Exception)
    True
    """


def page_message(exc: BaseException) -> str:
    """An error for the page: a work cap's advice to pass ``--max-steps`` (the command
    line's) becomes the explorer's own cap.

    Examples
    --------
    >>> from tetherdyn.explore.work import page_message
    >>> print(page_message(ValueError("needs 1e7 steps, more than the cap of 5e4; raise it "
    ...                               "with --max-steps N (max_steps= in Python) if you mean it")))
    needs 1e7 steps, more than the cap of 5e4 (the explorer's cap: a smaller grid, hold or range)
    """
    text = str(exc)
    head, sep, _ = text.partition("; raise it with --max-steps")
    return f"{head} (the explorer's cap: a smaller grid, hold or range)" if sep else text


def check(current: Callable[[], int], gen: int) -> Callable[..., None]:
    """A progress callback that raises :class:`Superseded` once ``current() != gen``.

    Parameters
    ----------
    current : callable
        The session's generation now.
    gen : int
        The job's generation.

    Returns
    -------
    callable
        ``check(*progress)``, for ``progress=`` of ``retrieval_map`` and ``simulate``.

    Examples
    --------
    >>> from tetherdyn.explore.work import Superseded, check
    >>> state = {"gen": 1}
    >>> ok = check(lambda: state["gen"], 1)
    >>> ok(0, 16)
    >>> state["gen"] = 2
    >>> try:
    ...     ok(1, 16)
    ... except Superseded:
    ...     print("stopped")
    stopped
    """

    def progress(*_done: Any) -> None:
        if current() != gen:
            raise Superseded

    return progress


class Worker:
    """One daemon thread running jobs in turn; an owner has at most one job waiting.

    Parameters
    ----------
    name : str
        The thread's name.

    Examples
    --------
    >>> import threading
    >>> from tetherdyn.explore.work import Worker
    >>> w, done = Worker("example"), threading.Event()
    >>> w.submit("me", done.set)
    >>> done.wait(10)
    True
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._cv = threading.Condition()
        self._waiting: dict[Hashable, Callable[[], None]] = {}
        self._thread: threading.Thread | None = None

    def submit(self, owner: Hashable, job: Callable[[], None]) -> None:
        """Queue ``job`` for ``owner``, replacing the owner's job still waiting.

        Parameters
        ----------
        owner : hashable
            Whose job (a session, or a session and a kind of work).
        job : callable
            ``job()``; it reports its own result and errors (an exception it lets out
            is dropped, so the worker keeps serving).

        Returns
        -------
        None
        """
        with self._cv:
            self._waiting.pop(owner, None)
            self._waiting[owner] = job
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self._thread.start()
            self._cv.notify()

    def cancel(self, owner: Hashable) -> None:
        """Drop ``owner``'s waiting job (a running one stops at its next check).

        Returns
        -------
        None
        """
        with self._cv:
            self._waiting.pop(owner, None)

    def waiting(self) -> int:
        """Jobs waiting now.

        Returns
        -------
        int
        """
        with self._cv:
            return len(self._waiting)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._waiting:
                    self._cv.wait()
                owner = next(iter(self._waiting))
                job = self._waiting.pop(owner)
            try:
                job()
            except Exception:  # a job reports its own errors; the worker keeps serving
                continue


#: Live maps, one at a time for the whole server.
MAPS = Worker("tetherdyn-explore-maps")
#: Clicked cells and designs, one at a time for the whole server.
CELLS = Worker("tetherdyn-explore-cells")
