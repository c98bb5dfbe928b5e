"""Keep long-lived objects out of the garbage collector's passes while a loop runs.

A full pass of CPython's collector visits every tracked object: over a set-up's 50,000 (the
robot model, the path, the stack) it takes tens of milliseconds on a slow machine, past the
watchdog of a real arm's 8 ms period. The objects built before a loop never become garbage
in it, so the loop freezes them (:func:`gc.freeze`) and a pass then visits only what the loop
allocates.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["set_up_frozen"]


@contextmanager
def set_up_frozen() -> Iterator[None]:
    """Keep the objects that exist now out of the collector's passes until the block ends.

    Nothing is done if something already froze them (an enclosing loop, the caller): the
    block then ends without unfreezing what it did not freeze.
    """
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
