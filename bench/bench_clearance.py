"""Problem.clearance from Python against bench_oracle --poses on the same poses (docs/python.md).

    PYTHONPATH=build/python python3 bench/bench_clearance.py PROBLEM [--poses 100000]
        [--rounds 5] [--bench build/bench/bench_oracle] [--threads N]

Writes N poses near the problem's start (fixed seed) to a text file, then alternates rounds of
one Python call and one bench_oracle run (process start and grid loading not timed), so that a
machine whose load changes affects both alike. Prints each time, the medians, their ratio, the
process CPU share during the Python calls and the load average.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import cmg


def poses_near(problem, count, seed):
    rng = np.random.default_rng(seed)
    scale = problem.normalization["scale"]
    poses = np.tile(problem.start, (count, 1))
    poses[:, :3] += rng.normal(0.0, 0.02 / scale, (count, 3))  # 0.02 normalized units
    poses[:, 3:] += rng.normal(0.0, 0.02, (count, 4))
    poses[:, 3:] /= np.linalg.norm(poses[:, 3:], axis=1)[:, None]
    return poses


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("problem")
    ap.add_argument("--poses", type=int, default=100000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--bench", default=os.path.join("build", "bench", "bench_oracle"))
    a = ap.parse_args()
    problem = cmg.Problem.load(a.problem)
    poses = poses_near(problem, a.poses, a.seed)
    with tempfile.TemporaryDirectory() as tmp:
        pose_file = os.path.join(tmp, "poses.txt")
        np.savetxt(pose_file, poses, fmt="%.17g")
        poses = np.loadtxt(pose_file)  # the very numbers bench_oracle reads
        values = problem.clearance(poses, threads=a.threads)  # grids built or read once
        env = dict(os.environ)
        if a.threads:
            env["OMP_NUM_THREADS"] = str(a.threads)
        py_times, cpp_times, shares = [], [], []
        for r in range(a.rounds):
            c0, t0 = time.process_time(), time.perf_counter()
            again = problem.clearance(poses, threads=a.threads)
            py_times.append(time.perf_counter() - t0)
            shares.append((time.process_time() - c0) / py_times[-1])
            assert np.array_equal(again, values)
            out = subprocess.run([a.bench, "--poses", pose_file, "--problem", a.problem,
                                  "--repeats", "1"], env=env, check=True, capture_output=True,
                                 text=True).stdout
            cpp_times.append(float(re.search(r"median ([0-9.]+) s", out).group(1)))
            checksum = float(re.search(r"checksum ([-0-9.e+]+)", out).group(1))
            print(f"round {r}: python {py_times[-1]:.4f} s (CPU share {shares[-1]:.2f} cores), "
                  f"bench_oracle {cpp_times[-1]:.4f} s", flush=True)
        assert abs(checksum - values.sum()) <= 1e-9 * max(1.0, abs(checksum)), (checksum, values.sum())
    py, cpp = statistics.median(py_times), statistics.median(cpp_times)
    print(f"poses {a.poses}  python median {py:.4f} s  bench_oracle median {cpp:.4f} s  "
          f"ratio {py / cpp:.3f}  CPU share (python) {statistics.median(shares):.2f} cores  "
          f"load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
