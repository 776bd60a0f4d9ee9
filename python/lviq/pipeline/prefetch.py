"""Reading ahead on a thread: the next measurements are deserialised while the core (which
releases the GIL in its heavy calls) processes the current ones. Order is unchanged, so
results are the same as reading inline."""

from __future__ import annotations

import os
import queue
import sys
import threading
from typing import Iterator

_DONE = object()
# The reader runs this much nicer than the process: it is a queue ahead, so its delay costs
# nothing, while the core's threads (scan update, map job) set the time per scan. On 2 cores
# an equal-priority reader took half the core's CPU when both wanted it (docs/liko.md §5).
READER_NICENESS = 10


def _name_this_thread(name: str) -> None:
    """Linux only: the name top -H and perf show (Python 3.11 names its threads for itself
    only). Best effort."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None).prctl(15, name.encode()[:15], 0, 0, 0)  # PR_SET_NAME
    except (OSError, AttributeError):
        pass


def _lower_this_threads_priority(by: int) -> None:
    """Linux only: there a thread has its own nice value (elsewhere setpriority would renice
    the whole process). Best effort: a refusal leaves the reader as it was."""
    if not sys.platform.startswith("linux"):
        return
    try:
        tid = threading.get_native_id()
        os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + by))
    except OSError:
        pass


class Prefetch:
    """Iterate `source` on a worker thread, `depth` items ahead, handed over in batches of
    `batch` (a queue hand-over costs ~5 us of CPU, more than many a measurement's decoding).
    Exceptions raised by the source are re-raised by the consumer after the items read before
    them; `close()` stops the worker (also on Ctrl-C)."""

    def __init__(self, source: Iterator, depth: int = 256, batch: int = 32):
        self._source = source
        self._batch = max(1, min(batch, depth))
        self._queue: queue.Queue = queue.Queue(maxsize=max(1, depth // self._batch))
        self._stop = threading.Event()
        self._current: Iterator = iter(())
        self._end = None  # after the current batch: None (more), _DONE, or the source's exception
        self._thread = threading.Thread(target=self._work, name="lviq-reader", daemon=True)
        self._thread.start()

    def _put(self, item) -> bool:
        while not self._stop.is_set():
            try:
                self._queue.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def _work(self) -> None:
        _name_this_thread(threading.current_thread().name)  # the Thread's own name, for the OS too
        _lower_this_threads_priority(READER_NICENESS)
        batch: list = []
        try:
            for item in self._source:
                batch.append(item)
                if len(batch) >= self._batch:
                    if not self._put((batch, None)):
                        return
                    batch = []
            self._put((batch, _DONE))
        except BaseException as exc:  # handed to the consumer, raised there
            self._put((batch, exc))
        finally:
            close = getattr(self._source, "close", None)
            if close is not None:
                close()

    def __iter__(self) -> "Prefetch":
        return self

    def __next__(self):
        item = next(self._current, _DONE)
        while item is _DONE:
            end = self._end
            if end is _DONE:
                raise StopIteration
            if end is not None:
                self._end = _DONE
                raise end
            batch, self._end = self._queue.get()
            self._current = iter(batch)
            item = next(self._current, _DONE)
        return item

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
