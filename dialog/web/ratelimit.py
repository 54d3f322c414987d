"""How often one client may start dialogs: a sliding window of the last minute per client address.

Opening a dialog builds an agent (a few megabytes and some milliseconds); without a limit one
client could fill the pool's places and hold everyone else out. :class:`OpenRate` lets each
client address make ``per_minute`` opens in any 60 seconds; the next is refused with the seconds
until a place frees (the HTTP layer's 429 and ``Retry-After``)::

    rate = OpenRate(2, clock=lambda: now)
    rate.take("10.0.0.1")        # 0.0: allowed
    rate.take("10.0.0.1")        # 0.0
    rate.take("10.0.0.1")        # 60.0 (seconds to wait), nothing taken

Memory is bounded: a client whose window has emptied is forgotten, and at most ``max_clients``
are remembered (the oldest is forgotten first).

>>> t = [0.0]
>>> rate = OpenRate(2, clock=lambda: t[0])
>>> rate.take("a"), rate.take("a"), rate.take("a"), rate.take("b")
(0.0, 0.0, 60.0, 0.0)
>>> t[0] = 30.0
>>> rate.take("a")
30.0
>>> t[0] = 60.0
>>> rate.take("a")
0.0
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable

__all__ = ["OpenRate", "WINDOW_SECONDS"]

#: The window of the limit.
WINDOW_SECONDS = 60.0


class OpenRate:
    """At most ``per_minute`` opens per client in any :data:`WINDOW_SECONDS` (thread-safe; mutable).

    Args:
        per_minute: opens one client may make in a window.
        clock: seconds (tests pass a fake one).
        max_clients: clients remembered at once.

    Raises:
        ValueError: for a ``per_minute`` or ``max_clients`` below 1.
    """

    def __init__(self, per_minute: int, *, clock: Callable[[], float] = time.monotonic, max_clients: int = 10_000) -> None:
        if not isinstance(per_minute, int) or isinstance(per_minute, bool) or per_minute < 1:
            raise ValueError(f"per_minute must be a positive integer, found {per_minute!r}")
        if not isinstance(max_clients, int) or max_clients < 1:
            raise ValueError(f"max_clients must be a positive integer, found {max_clients!r}")
        self.per_minute = per_minute
        self.max_clients = max_clients
        self._clock = clock
        self._opens: OrderedDict[str, deque[float]] = OrderedDict()
        self._lock = threading.Lock()

    def take(self, client: str) -> float:
        """Count one open of ``client`` and return 0.0, or, when its window is full, count nothing and
        return the seconds until the oldest open leaves the window."""
        now = self._clock()
        with self._lock:
            opens = self._opens.get(client)
            if opens is None:
                opens = self._opens[client] = deque()
                while len(self._opens) > self.max_clients:
                    self._opens.popitem(last=False)
            self._opens.move_to_end(client)
            while opens and now - opens[0] >= WINDOW_SECONDS:
                opens.popleft()
            if len(opens) >= self.per_minute:
                return max(0.0, opens[0] + WINDOW_SECONDS - now)
            opens.append(now)
            self._forget_idle(now)
            return 0.0

    def _forget_idle(self, now: float) -> None:
        """Drop the least recently seen clients whose windows are empty (call with the lock held)."""
        while len(self._opens) > 1:
            client, opens = next(iter(self._opens.items()))
            if opens and now - opens[-1] < WINDOW_SECONDS:
                break
            del self._opens[client]

    def clients(self) -> int:
        """How many clients are remembered."""
        with self._lock:
            return len(self._opens)
