"""Ctrl-C from Python: a SIGINT sent by the test while cmg.replay checks a long path, and while
the SDF grids are built (Problem.clearance, cmg.plan, cmg.replay of a path file), raises
KeyboardInterrupt soon, leaves no thread running and no grid in the cache.

The bound is 2 s from the signal to the exception (measured well under 0.5 s on the 2-core
machine, loaded); the stages interrupted here take more than 10 s there when they do not poll the
stop flag, so a stage that does not poll fails the test.
"""
import json
import math
import os
import shutil
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import cmg

SOURCE = Path(os.environ.get("CMG_SOURCE_DIR", Path(__file__).resolve().parents[2]))
PEG = SOURCE / "scenes" / "peg_in_hole.json"
RING = SOURCE / "scenes" / "ring_on_rod.json"
BOUND = 2.0  # seconds from the signal to KeyboardInterrupt
# Nodes along the longest axis of a grid that takes over 10 s to build (peg_in_hole's static
# part: 400^3).
BIG = 400


def thread_counts():
    return threading.active_count(), len(os.listdir("/proc/self/task"))


def expect_no_thread_left(before):
    """The worker and its OpenMP team end soon after the call (at most 2 s on a loaded machine)."""
    deadline = time.monotonic() + 2
    while thread_counts()[1] > before[1] and time.monotonic() < deadline:
        time.sleep(0.05)
    assert thread_counts()[0] == before[0]
    assert thread_counts()[1] <= before[1], (thread_counts(), before)


def interrupted_after(seconds, call):
    """Runs call() with SIGINT sent `seconds` into it; the time from the signal to the
    KeyboardInterrupt that call() must raise."""
    sent = []

    def send():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(seconds, send)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
        raised = time.monotonic()
    finally:
        timer.cancel()  # the call ended early: no signal into the rest of the test session
        timer.join()
    assert sent, "the call ended before the signal"
    return raised - sent[0]


def no_files(folder):
    return not folder.exists() or not any(folder.rglob("*"))


@pytest.fixture(scope="module")
def ring_path(tmp_path_factory):
    """ring_on_rod's path (it slides along the rod, in contact) as a file, with its cache."""
    cache = tmp_path_factory.mktemp("cache")
    problem = cmg.Problem.load(RING, sdf_resolution=64, cache_dir=str(cache))
    result = cmg.plan(problem, sdf_resolution=64, cache_dir=str(cache), quiet=True, seed=3,
                      threads=2)
    assert result.solved, result.message
    return cache, Path(result.save(tmp_path_factory.mktemp("plan")))


def test_ctrl_c_during_the_replay_of_a_long_path(ring_path, monkeypatch):
    cache, path_file = ring_path
    monkeypatch.setenv("CMG_CACHE_DIR", str(cache))  # the plan's grids, the pieces once made
    t0 = time.monotonic()
    assert cmg.replay(path_file)["verdict"] == "pass"
    once = time.monotonic() - t0
    # Back and forth along the path (an odd count ends at the goal), over 12 s of checks.
    poses = np.loadtxt(path_file)
    laps = max(3, math.ceil(12 / once)) | 1
    long_file = path_file.with_name("long.path")
    np.savetxt(long_file, np.concatenate([poses if k % 2 == 0 else poses[::-1]
                                          for k in range(laps)]), fmt="%.17g")
    shutil.copy(str(path_file) + ".json", str(long_file) + ".json")
    before = thread_counts()
    latency = interrupted_after(1.5, lambda: cmg.replay(long_file))
    assert latency < BOUND, (latency, once, laps)
    expect_no_thread_left(before)


def test_ctrl_c_during_a_grid_build(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("CMG_CACHE_DIR", str(cache))
    # A path file whose sidecar asks for BIG grids (planned on small ones, no cache).
    small = cmg.plan(cmg.Problem.load(PEG, sdf_resolution=64, no_cache=True), sdf_resolution=64,
                     no_cache=True, quiet=True, seed=3, time_limit=60)
    assert small.solved, small.message
    path_file = Path(small.save(tmp_path / "plan"))
    sidecar = json.loads(Path(str(path_file) + ".json").read_text())
    sidecar["setup"]["sdf"]["resolution"] = BIG
    Path(str(path_file) + ".json").write_text(json.dumps(sidecar))

    problem = cmg.Problem.load(PEG, sdf_resolution=BIG, cache_dir=str(cache))
    calls = {
        "Problem.clearance": lambda: problem.clearance(problem.start[None, :]),
        "plan": lambda: cmg.plan(problem, sdf_resolution=BIG, cache_dir=str(cache), quiet=True),
        "replay": lambda: cmg.replay(path_file),
    }
    for name, call in calls.items():
        before = thread_counts()
        latency = interrupted_after(1.0, call)
        assert latency < BOUND, (name, latency)
        # Nothing of the interrupted grid: no file, no temporary.
        assert no_files(cache), (name, [p.name for p in cache.rglob("*")])
        expect_no_thread_left(before)
