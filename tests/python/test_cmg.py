"""The Python package against the command line: same path bytes, arrays, errors, Ctrl-C.

Run by CTest (tests/CMakeLists.txt) with PYTHONPATH at build/python and CMG_EXE, CMG_SOURCE_DIR
set; `PYTHONPATH=build/python CMG_EXE=build/cmg CMG_SOURCE_DIR=. python3 -m pytest tests/python`
runs it by hand.
"""
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import cmg

SOURCE = Path(os.environ.get("CMG_SOURCE_DIR", Path(__file__).resolve().parents[2]))
EXE = os.environ.get("CMG_EXE", str(SOURCE / "build" / "cmg"))
PEG = SOURCE / "scenes" / "peg_in_hole.json"
RING = SOURCE / "scenes" / "ring_on_rod.json"  # its path slides along the rod, in contact
# Small grids, no cache: quick, and the same grids for the command line and Python.
SETUP = dict(sdf_resolution=64, no_cache=True)
QUICK = dict(SETUP, quiet=True, time_limit=60, seed=3)


def cli_args(options):
    args = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is not False:
            args += [flag, str(value)]
    return args


def untimed(value):
    """`value` without its timings (keys "seconds", "*_s", "*_seconds")."""
    if isinstance(value, dict):
        return {k: untimed(v) for k, v in value.items()
                if k != "seconds" and not k.endswith("_s") and not k.endswith("_seconds")}
    if isinstance(value, list):
        return [untimed(v) for v in value]
    return value


@pytest.fixture(scope="module")
def peg():
    # The grids clearance() queries: the plans' own.
    return cmg.Problem.load(PEG, **SETUP)


@pytest.fixture(scope="module")
def peg_plan(peg):
    return cmg.plan(peg, **QUICK)


def test_same_path_bytes_as_the_command_line(peg_plan, tmp_path):
    assert peg_plan.solved, peg_plan.message
    subprocess.run([EXE, "plan", str(PEG), "--out", str(tmp_path / "cli")] + cli_args(QUICK),
                   check=True, stdout=subprocess.DEVNULL)
    saved = Path(peg_plan.save(tmp_path / "py"))
    assert saved == (tmp_path / "py" / "peg_in_hole.path").resolve()
    cli = (tmp_path / "cli" / "peg_in_hole.path").read_bytes()
    assert saved.read_bytes() == cli
    assert (tmp_path / "py" / "config.json").read_bytes() == (tmp_path / "cli" / "config.json").read_bytes()
    # The reports agree but for times, memory and the output names.
    ours = json.loads((tmp_path / "py" / "peg_in_hole.path.json").read_text())
    theirs = json.loads((tmp_path / "cli" / "peg_in_hole.path.json").read_text())
    for key in ("solved", "status", "message", "attempts", "path", "revalidation", "exact_check",
                "exact_repair", "parameters", "setup", "max_penetration", "start_clearance",
                "goal_clearance", "normalization", "problem", "problem_file"):
        assert untimed(ours[key]) == untimed(theirs[key]), key
    assert ours["path_file"] == str(saved)
    assert peg_plan.report["solved"] is True
    assert peg_plan.report["path"]["poses"] == len(peg_plan.path)


def test_arrays_have_their_shapes_and_types(peg, peg_plan):
    v, f = peg.static_mesh
    assert v.dtype == np.float64 and v.ndim == 2 and v.shape[1] == 3
    assert f.dtype == np.int32 and f.shape[1] == 3 and f.max() < len(v) and f.min() >= 0
    mv, mf = peg.moving_mesh
    assert mv.shape[1] == 3 and mf.shape[1] == 3
    assert peg.start.shape == (7,) and peg.goal.shape == (7,)
    assert abs(np.linalg.norm(peg.start[3:]) - 1) < 1e-12
    path = peg_plan.path
    assert path.dtype == np.float64 and path.shape[1] == 7 and len(path) >= 2
    # The first pose is the start, the last the goal, quaternion w last as in the .path file.
    assert np.allclose(path[0], peg.start) and np.allclose(path[-1], peg.goal)
    n = peg.normalization
    assert n["scale"] > 0 and len(n["center"]) == 3


def test_clearance_is_vectorized_and_matches_the_report(peg, peg_plan):
    c = peg.clearance(np.stack([peg.start, peg.goal]))
    assert c.shape == (2,) and c.dtype == np.float64
    assert c[0] == pytest.approx(peg_plan.report["start_clearance"], rel=1e-12)
    assert c[1] == pytest.approx(peg_plan.report["goal_clearance"], rel=1e-12)
    along = peg.clearance(peg_plan.path)
    assert along.shape == (len(peg_plan.path),)
    # One call of many rows equals the rows one by one, on any thread count.
    one = np.array([peg.clearance(p[None, :], threads=1)[0] for p in peg_plan.path[:20]])
    assert np.array_equal(one, along[:20])
    # A path within delta: no pose deeper than delta (in input units) by the grids.
    delta = peg_plan.report["setup"]["oracle"]["delta"] / peg.normalization["scale"]
    assert along.min() > -delta


@pytest.fixture(scope="module")
def ring(tmp_path_factory):
    cache = str(tmp_path_factory.mktemp("cache"))
    problem = cmg.Problem.load(RING, sdf_resolution=64, cache_dir=cache)
    return problem, dict(sdf_resolution=64, cache_dir=cache, quiet=True, seed=3, threads=2)


def test_contacts_have_points_normals_depths(ring):
    problem, options = ring
    result = cmg.plan(problem, **options)
    assert result.solved, result.message
    c = problem.clearance(result.path)
    tight = result.path[int(np.argmin(c))]
    k = problem.contacts(tight)
    n = len(k["depths"])
    assert n > 0
    assert k["points"].shape == (n, 3) and k["normals"].shape == (n, 3)
    assert k["points"].dtype == np.float64 and k["depths"].dtype == np.float64
    assert np.allclose(np.linalg.norm(k["normals"], axis=1), 1)
    assert k["reverse"].dtype == np.bool_
    # The deepest contact is the clearance (samples' minimum), up to float storage.
    assert k["depths"].max() == pytest.approx(-c.min(), rel=1e-4, abs=1e-7)
    delta = result.report["setup"]["oracle"]["delta"] / problem.normalization["scale"]
    assert np.all(np.abs(k["depths"]) < delta * (1 + 1e-6))
    # Contact points lie near the moving part's surface at that pose (within the grid's error).
    v, _ = problem.moving_mesh
    x, q = tight[:3], tight[3:]
    w, xyz = q[3], q[:3]
    rotated = v + 2 * np.cross(xyz, np.cross(xyz, v) + w * v)  # R(q) v, quaternion w last
    world = rotated + x
    nearest = np.min(np.linalg.norm(world[None, :, :] - k["points"][:50, None, :], axis=2), axis=1)
    size = np.ptp(world, axis=0).max()
    assert nearest.max() < 0.2 * size


def test_bad_input_raises_the_command_lines_errors(peg, tmp_path):
    with pytest.raises(FileNotFoundError, match="problem file not found"):
        cmg.Problem.load(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(ValueError):
        cmg.Problem.load(bad)
    with pytest.raises(ValueError) as python_error:
        cmg.plan(peg, time_limit=-1)
    # The same message as the command line's (exit code 2).
    cli = subprocess.run([EXE, "plan", str(PEG), "--time-limit", "-1"], capture_output=True, text=True)
    assert cli.returncode == 2
    assert cli.stderr.strip() == "error: " + str(python_error.value)
    assert "--time-limit must be" in str(python_error.value)
    with pytest.raises(ValueError, match="--threads"):
        cmg.Problem.load(PEG, threads="many")
    with pytest.raises(TypeError, match="load\\(\\) got an unexpected keyword argument 'eta'"):
        cmg.Problem.load(PEG, eta=0.1)
    with pytest.raises(ValueError, match="--sampler sets cmg's sampler"):
        cmg.plan(peg, planner="rrt", sampler="uniform")
    with pytest.raises(TypeError, match="unexpected keyword argument 'eat'"):
        cmg.plan(peg, eat=0.1)
    with pytest.raises(ValueError):
        cmg.plan(peg, eta="fast")
    with pytest.raises(ValueError, match=r"shape \(N, 7\)"):
        peg.clearance(np.zeros((3, 6)))
    with pytest.raises(ValueError, match="pose 1"):
        peg.clearance(np.array([peg.start, [0, 0, 0, 0, 0, 0, 0]]))
    with pytest.raises(FileNotFoundError):
        cmg.replay(tmp_path / "missing.path")


def test_every_option_is_in_the_docstring_and_the_stub():
    doc = cmg.plan.__doc__
    stub = cmg._stub()
    options = cmg._options()
    assert len(options) > 50
    for o in options:
        assert f"  {o['keyword']}: {o['type']} = " in doc, o
        assert f"    {o['keyword']}: {o['type']} = " in stub, o
    assert "time_limit: float = 600" in doc and "seed: int = 1" in doc
    assert "reverse: bool = True" in doc
    built = Path(cmg.__file__).with_name("cmg.pyi")
    assert built.read_text() == stub


def test_replay_and_render(peg_plan):
    report = cmg.replay(peg_plan)
    assert report["verdict"] == "pass", report.get("failures")
    strip = cmg.render_strip(peg_plan, width=160, height=120, panels=3)
    assert strip.dtype == np.uint8 and strip.shape == (120, 480, 3)
    assert strip.std() > 5  # not a blank image
    frames = cmg.render_frames(peg_plan, count=2, width=64, height=48)
    assert frames.shape == (2, 48, 64, 3) and frames.dtype == np.uint8


def test_replay_of_a_saved_path_file_equals_the_results(peg_plan, tmp_path):
    path_file = peg_plan.save(tmp_path)
    from_file = cmg.replay(path_file)
    assert from_file["verdict"] == "pass"


def thread_count():
    return len(os.listdir("/proc/self/task"))


def test_ctrl_c_interrupts_a_long_plan_and_leaves_no_thread(ring):
    # 10^8 shortcut attempts take minutes; the grids come from the cache (the contacts test's
    # plan, or this one's first), so the signal finds the plan searching or shortcutting.
    problem, options = ring
    cmg.plan(problem, **dict(options, max_iterations=1))  # grids and thread pools once
    long_plan = dict(options, shortcut_attempts=10**8)
    before = thread_count()
    sent = []

    def interrupt():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(1.5, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        cmg.plan(problem, **long_plan)
    raised = time.monotonic()
    timer.join()
    assert sent and raised - sent[0] < 1.0, raised - sent[0]
    deadline = time.monotonic() + 2
    while thread_count() > before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert thread_count() <= before
