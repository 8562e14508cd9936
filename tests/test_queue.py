"""The bad-triangle queue of the refinement kernel: buckets of entries checked when popped."""

import numpy as np
import pytest

from cad_cornerlop.refine import _state as S
from cad_cornerlop.refine._triangles import queue_pop, queue_push


def _queue(n_slots, n_entries):
    cnt = np.zeros(S.N_CNT, np.int64)
    cnt[S.QT_FREE] = -1
    cnt[S.QT_HEAD] = S.N_BUCKET
    return (np.full(n_entries, -1, np.int64), np.full(n_entries, -1, np.int64),
            np.full(n_entries, -1, np.int64), np.full(S.N_BUCKET, -1, np.int64),
            np.zeros(n_slots, np.int64), cnt)


def _drain(q):
    qe, qn, qeb, qhead, tq, cnt = q
    out = []
    while cnt[S.QT_LEN] > 0:
        out.append(int(queue_pop(qe, qn, qhead, tq, cnt)))
    return out


@pytest.mark.slow
def test_lowest_bucket_first_newest_first_within_a_bucket():
    q = _queue(10, 32)
    for t, b in ((1, 5), (2, 3), (3, 5), (4, 3), (5, 9)):
        queue_push(*q[:5], q[5], t, b)
    assert _drain(q) == [4, 2, 3, 1, 5]


def test_a_reused_slot_moves_to_its_new_bucket_and_the_old_entry_goes_stale():
    """Slot 7 was queued for a big triangle (bucket 40); the cavity gave the slot to a small
    bad triangle (bucket 2): it is served at bucket 2, and its bucket-40 entry is skipped."""
    q = _queue(10, 32)
    queue_push(*q[:5], q[5], 7, 40)
    queue_push(*q[:5], q[5], 8, 20)
    queue_push(*q[:5], q[5], 7, 2)
    assert _drain(q) == [7, 8, -1]


def test_pushing_again_into_the_same_bucket_keeps_the_place():
    q = _queue(10, 32)
    queue_push(*q[:5], q[5], 1, 4)
    queue_push(*q[:5], q[5], 2, 4)
    queue_push(*q[:5], q[5], 1, 4)  # still waiting there: not moved to the front, no new entry
    assert q[5][S.QT_LEN] == 2
    assert _drain(q) == [2, 1]


def test_entries_are_recycled_and_a_full_queue_drops_and_counts():
    q = _queue(10, 3)
    for t in range(3):
        queue_push(*q[:5], q[5], t, 1)
    queue_push(*q[:5], q[5], 9, 1)  # no entry left
    assert q[5][S.QT_DROP] == 1 and q[5][S.QT_LEN] == 3
    assert _drain(q) == [2, 1, 0]
    for t in range(3):  # the freed entries serve again
        queue_push(*q[:5], q[5], t, 2)
    assert q[5][S.QT_BUMP] == 3 and _drain(q) == [2, 1, 0]
