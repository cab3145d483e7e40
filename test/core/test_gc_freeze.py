import gc
import weakref

from crossmodal_ros.core.gc_freeze import freeze_startup_objects


class Node:
    pass


def test_startup_objects_frozen_and_later_cycles_still_collected():
    keep = [[i] for i in range(1000)]  # long-lived start-up objects
    try:
        frozen, ms = freeze_startup_objects()
        assert frozen >= len(keep) and ms >= 0.0
        a, b = Node(), Node()
        a.other, b.other = b, a  # a reference cycle created after start-up
        ref = weakref.ref(a)
        del a, b
        gc.collect()
        assert ref() is None
    finally:
        gc.unfreeze()
