"""crmsim.process: freezing the heap keeps objects alive then, and only those, out of collections."""
import gc
import weakref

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
