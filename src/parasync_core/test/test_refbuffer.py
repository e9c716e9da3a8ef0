# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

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


def test_cached_lookups_equal_a_plain_search_through_random_adds_gets_and_releases():
    """The current-chunk cache and the early-out of release_before change no answer."""
    rng = np.random.default_rng(3)
    b, stored = ReferenceBuffer(), {'joint': {}, 'task': {}}
    k0 = {'joint': 0, 'task': 0}
    for _ in range(400):
        op, space = rng.integers(3), ('joint', 'task')[rng.integers(2)]
        if op == 0:
            n = int(rng.integers(1, 7))
            arrays = chunk(k0[space], n, scale=rng.normal())
            b.add(space, k0[space], *arrays)
            stored[space][k0[space]] = arrays
            k0[space] += n
        elif op == 1:
            k = int(rng.integers(0, max(k0.values()) + 2))
            want = [next(((a[0][k - s], a[1][k - s], a[2][k - s]) for s, a in stored[sp].items()
                          if s <= k < s + len(a[0])), None) for sp in ('joint', 'task')]
            got = b.get(k, need_task=False)
            if want[0] is None:
                assert got is None
            else:
                np.testing.assert_array_equal([got.q, got.qd, got.qdd], want[0])
                if want[1] is None:
                    assert got.x is None
                else:
                    np.testing.assert_array_equal([got.x, got.xd, got.xdd], want[1])
        else:
            k = int(rng.integers(0, max(k0.values()) + 2))
            b.release_before(k)
            for sp in stored:
                stored[sp] = {s: a for s, a in stored[sp].items() if s + len(a[0]) > k}
        assert len(b) == sum(len(c) for c in stored.values())
