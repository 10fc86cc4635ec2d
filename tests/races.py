"""Threads racing an attacker: the shared harness of the thread-safety tests.

:func:`race` runs the same work in several threads while another thread attacks the state they
share (e.g. clears :mod:`cdpr.cache`) at a fixed period.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any


def race(work: Callable[[int], Any], n_threads: int, attack: Callable[[], Any], every: float
         ) -> dict:
    """``work(k)`` (its answers) in ``n_threads`` threads while ``attack()`` runs every ``every`` s.

    Returns each thread's answers; an exception in any thread fails the test.
    """
    stop, errors, got = threading.Event(), [], {}

    def worker(k: int) -> None:
        try:
            got[k] = work(k)
        except BaseException as err:
            errors.append(err)

    def attacker() -> None:
        while not stop.wait(every):
            attack()

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(n_threads)]
    a = threading.Thread(target=attacker)
    a.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    stop.set()
    a.join()
    assert not errors, errors
    return got
