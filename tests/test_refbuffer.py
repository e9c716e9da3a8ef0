"""The controller's rotary buffer: look-up by tick, refusal without a reference, release of used chunks."""
import numpy as np

from parasync_core.refbuffer import ReferenceBuffer


def chunk(k0, n, scale=1.0):
    k = np.arange(k0, k0 + n)[:, None] * np.ones(3) * scale
    return k, k + 0.1, k + 0.2


def test_lookup_by_tick_across_chunks_and_refusal_when_missing():
    b = ReferenceBuffer()
    b.add('joint', 0, *chunk(0, 5))
    assert b.get(0, need_task=True) is None            # task part missing: never act on half a reference
    r = b.get(3, need_task=False)
    np.testing.assert_array_equal(r.q, [3, 3, 3])
    np.testing.assert_array_equal(r.qdd, [3.2, 3.2, 3.2])
    assert r.x is None
    assert b.get(5, need_task=False) is None           # beyond what has arrived
    b.add('joint', 5, *chunk(5, 5))
    b.add('task', 0, *chunk(0, 10, scale=-1.0))
    r = b.get(7)
    np.testing.assert_array_equal(r.q, [7, 7, 7])
    np.testing.assert_array_equal(r.x, [-7, -7, -7])


def test_release_forgets_only_chunks_that_ended():
    b = ReferenceBuffer()
    b.add('joint', 0, *chunk(0, 5))
    b.add('joint', 5, *chunk(5, 5))
    b.release_before(5)
    assert len(b) == 1 and b.get(4, need_task=False) is None and b.get(5, need_task=False) is not None
    b.release_before(9)
    assert len(b) == 1
