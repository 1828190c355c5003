"""Tests of vsmlab.analysis._pool: the worker pool of stiffness_table (threads, or forked processes)."""

import os
import threading

import pytest

from vsmlab.analysis._pool import fork_available, forked_work, worker_pool


def _run(function, items, **kwargs):
    """Every ``(indices, results)`` task of a :func:`worker_pool`, and the item results in item order."""
    with worker_pool(function, items, **kwargs) as results:
        tasks = list(results)
    by_item = {i: r for indices, rs in tasks for i, r in zip(indices, rs)}
    return tasks, [by_item[i] for i in range(len(items))]


@pytest.mark.parametrize("workers", [1, 3])
def test_threads_give_every_result_in_item_order(workers):
    tasks, results = _run(lambda x: x * x, list(range(7)), workers=workers)
    assert results == [x * x for x in range(7)]
    assert [indices for indices, _ in tasks] == [[i] for i in range(7)]  # one task per item, in order


def test_threads_ignore_together_and_pack_and_do_not_fork():
    called = []
    tasks, results = _run(lambda x: os.getpid(), [0, 1, 2], workers=2, together=[0, 2], pack=str,
                          before_fork=lambda: called.append(1))
    assert results == [os.getpid()] * 3 and called == []
    assert len(tasks) == 3


def test_one_worker_never_forks_even_when_processes_are_preferred():
    _, results = _run(lambda x: os.getpid(), [0, 1, 2], workers=1, processes=True)
    assert results == [os.getpid()] * 3


@pytest.mark.skipif(not fork_available(), reason="no fork on this platform")
def test_forked_workers_inherit_the_work_and_send_back_packed_results():
    main = threading.get_ident()
    built = []
    unpicklable = [lambda: 1, lambda: 2, lambda: 3, lambda: 4]  # inherited, never pickled

    def function(item):
        return (os.getpid(), item() + sum(built))

    tasks, results = _run(function, unpicklable, workers=2, processes=True, together=[1, 3],
                          before_fork=lambda: built.append(10), pack=lambda r: ("packed", *r))
    assert built == [10] and threading.get_ident() == main  # before_fork ran once, here
    assert [r[0] for r in results] == ["packed"] * 4
    assert [r[2] for r in results] == [11, 12, 13, 14]  # the state built before the fork is inherited
    assert all(r[1] != os.getpid() for r in results)  # computed in other processes
    assert tasks[0][0] == [1, 3] and results[1][1] == results[3][1]  # the together items first, in one worker
    assert [indices for indices, _ in tasks[1:]] == [[0], [2]]
    assert forked_work() == ()  # nothing left behind for the next pool


@pytest.mark.skipif(not fork_available(), reason="no fork on this platform")
def test_a_failing_item_raises_and_leaves_nothing_behind():
    def function(item):
        if item == 2:
            raise ValueError("item 2")
        return item

    with pytest.raises(ValueError, match="item 2"):
        _run(function, [0, 1, 2, 3], workers=2, processes=True)
    assert forked_work() == ()
