"""Reading ahead on a thread keeps the order, hands on the reader's errors, stops when closed."""

from __future__ import annotations

import os
import sys
import threading

import pytest

from lviq.pipeline.prefetch import Prefetch


def test_same_items_in_the_same_order():
    assert list(Prefetch(iter(range(1000)), depth=7)) == list(range(1000))


def test_a_reader_error_reaches_the_consumer():
    def source():
        yield 1
        raise ValueError("broken file")

    it = Prefetch(source())
    assert next(it) == 1
    with pytest.raises(ValueError, match="broken file"):
        next(it)


def test_close_stops_the_worker_and_closes_the_source():
    closed = threading.Event()

    def source():
        try:
            n = 0
            while True:
                yield n
                n += 1
        finally:
            closed.set()

    it = Prefetch(source(), depth=4)
    assert [next(it) for _ in range(3)] == [0, 1, 2]
    it.close()
    assert closed.is_set() and not it._thread.is_alive()


@pytest.mark.parametrize("n", [0, 31, 32, 33, 100])
def test_batches_hand_on_every_item_then_the_error(n):
    def source():
        yield from range(n)
        raise ValueError("truncated")

    it = Prefetch(source(), batch=32)
    got = []
    with pytest.raises(ValueError, match="truncated"):
        for x in it:
            got.append(x)
    assert got == list(range(n))
    assert list(it) == []  # and then it is over


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice values are Linux's")
def test_the_reader_runs_nicer_than_the_consumer():
    from lviq.pipeline.prefetch import READER_NICENESS

    def niceness():
        return os.getpriority(os.PRIO_PROCESS, threading.get_native_id())

    before = niceness()

    def source():
        yield niceness()  # evaluated on the reader's thread

    (reader,) = list(Prefetch(source()))
    assert reader == min(19, before + READER_NICENESS)
    assert niceness() == before  # the consumer (and the process) keep theirs


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="thread names are set on Linux only")
def test_the_reader_thread_is_named_for_the_operating_system():
    def source():  # evaluated on the reader's thread
        with open(f"/proc/self/task/{threading.get_native_id()}/comm") as f:
            yield f.read().strip()

    assert list(Prefetch(source())) == ["lviq-reader"]
