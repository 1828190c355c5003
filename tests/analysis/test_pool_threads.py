"""The worker pool's own threads (vsmlab.analysis._pool._Threads, in place of ThreadPoolExecutor): results in
order, a failing item raised in its place, no task taken after the consumer stops, every thread joined."""

import threading
import time

import pytest

from vsmlab.analysis._pool import _Threads, worker_pool


@pytest.mark.parametrize("workers", [1, 2, 5])
def test_results_come_in_task_order_whatever_finishes_first(workers):
    def slow_first(x):
        time.sleep(0.02 if x == 0 else 0.0)  # item 0 finishes last with several threads
        return x * 10

    with _Threads(workers) as pool:
        assert list(pool.map(slow_first, range(6))) == [0, 10, 20, 30, 40, 50]
    assert all(not t.is_alive() for t in pool._threads)
    assert len(pool._threads) == min(workers, 6)


def test_no_task_gives_no_thread():
    with _Threads(3) as pool:
        assert list(pool.map(lambda x: x, [])) == []
    assert pool._threads == []


def test_a_failing_task_raises_in_its_place_after_the_results_before_it():
    def function(x):
        if x == 2:
            raise KeyError("item 2")
        return x

    seen = []
    with pytest.raises(KeyError, match="item 2"):
        with worker_pool(function, [0, 1, 2, 3], workers=2) as results:
            for indices, values in results:
                seen.append((indices, values))
    assert seen == [([0], [0]), ([1], [1])]


def test_leaving_early_takes_no_more_tasks_and_joins_the_threads():
    started = []
    lock = threading.Lock()

    def function(x):
        with lock:
            started.append(x)
        time.sleep(0.01)
        return x

    with _Threads(2) as pool:
        for value in pool.map(function, range(50)):
            if value == 1:
                break
    assert all(not t.is_alive() for t in pool._threads)
    assert len(started) < 50  # the rest were never started


def test_one_worker_runs_the_items_in_order_in_one_other_thread():
    idents = []
    order = []

    def function(x):
        idents.append(threading.get_ident())
        order.append(x)
        return x

    with worker_pool(function, list(range(5)), workers=1) as results:
        assert [values for _, values in results] == [[0], [1], [2], [3], [4]]
    assert order == [0, 1, 2, 3, 4] and len(set(idents)) == 1 and idents[0] != threading.get_ident()
