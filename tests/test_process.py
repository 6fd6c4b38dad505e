"""crmsim.process: freezing the heap keeps objects alive then, and only those, out of collections;
forked_map gives the plain loop's results in its order."""
import gc
import multiprocessing
import os
import weakref

import pytest

from crmsim import process


class _Node:
    pass


def _cycle():
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return weakref.ref(a)


def test_freeze_heap_keeps_earlier_cycles_and_collects_later_ones():
    gc.collect()
    before = gc.get_freeze_count()
    early = _cycle()                     # unreachable garbage, not yet collected, when the heap is frozen
    try:
        process.freeze_heap()
        assert gc.get_freeze_count() > before
        late = _cycle()                  # made after the freeze: collected as usual
        gc.collect()
        assert late() is None
        assert early() is not None       # frozen: kept until the process ends (the documented cost)
    finally:
        gc.unfreeze()                    # give the rest of the test session its collector back
        gc.collect()
    assert early() is None


def test_forked_map_returns_the_loops_results_in_order_from_other_processes():
    data = {"scale": 3}                          # reached through the closure: inherited, never pickled
    out = process.forked_map(lambda i: (i * data["scale"], os.getpid()), 7, processes=2)
    assert [v for v, _ in out] == [3 * i for i in range(7)]
    assert os.getpid() not in {pid for _, pid in out}
    assert process.forked_map(lambda i: (i, os.getpid()), 3) == [(i, os.getpid()) for i in range(3)]


def test_forked_map_raises_a_tasks_error():
    def task(i):
        if i == 2:
            raise ValueError("item 2 is bad")
        return i

    with pytest.raises(ValueError, match="item 2 is bad"):
        process.forked_map(task, 4, processes=2)


@pytest.mark.skipif(process.fork_processes(2, 2) == 1, reason="forked_map runs in this process here")
def test_forked_workers_inherit_the_heap_frozen_and_the_parent_gets_it_back_as_it_was():
    gc.unfreeze()
    try:
        inherited = {"rows": list(range(1000))}
        out = process.forked_map(lambda i: (gc.get_freeze_count(), len(inherited["rows"])), 2, processes=2)
        assert all(frozen > 1000 and n == 1000 for frozen, n in out), out
        assert gc.get_freeze_count() == 0         # thawed: the parent's later collections see its heap again
        process.freeze_heap()                     # a process that froze its heap itself keeps it frozen
        frozen = gc.get_freeze_count()
        process.forked_map(lambda i: i, 2, processes=2)
        assert gc.get_freeze_count() >= frozen
    finally:
        gc.unfreeze()


def test_fork_processes_one_per_item_at_most_and_one_without_fork(monkeypatch):
    assert process.fork_processes(8, 3) == 3
    assert process.fork_processes(0, 3) == 1
    monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    assert process.fork_processes(2, 9) == 1


def test_share_out_gives_the_next_task_to_whichever_thread_is_free():
    import threading
    import time

    main = threading.get_ident()
    done = []

    def task(i):
        done.append((i, threading.get_ident() == main))
        time.sleep(0.005 if threading.get_ident() == main else 0.05)    # the helper's core is slow

    process.share_out(task, 40, threads=2)
    assert sorted(i for i, _ in done) == list(range(40))                 # every task once
    by_main = sum(on_main for _, on_main in done)
    assert 40 - by_main >= 1 and by_main > 3 * (40 - by_main)           # an even split would be 20 and 20


def test_share_out_stops_at_a_failing_task_and_raises_it():
    import threading

    started = []
    lock = threading.Lock()

    def task(i):
        with lock:
            started.append(i)
        if i == 3:
            raise ValueError("task 3")

    with pytest.raises(ValueError, match="task 3"):
        process.share_out(task, 1000, threads=2)
    assert len(started) < 1000
