"""Quick start: plan a built-in puzzle, prove the path, draw it and plot its clearance.

    PYTHONPATH=build/python python3 examples/quickstart.py [output folder]

Writes quickstart.png (the frame strip above the clearance along the path) and the plan's files
(what `cmg plan --out` writes) into the output folder (default: out/quickstart).
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import cmg

here = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out") / "quickstart"

# A built-in puzzle (scenes/): a peg in a hole with a small clearance.
problem = cmg.Problem.load(here.parent / "scenes" / "peg_in_hole.json")
result = cmg.plan(problem, seed=1, time_limit=60, sdf_resolution=128, quiet=True)
print(f"plan: {result.status}, solved {result.solved}: {result.message}")
if not result.solved:
    sys.exit(1)
print("path file:", result.save(out))

replay = cmg.replay(result)
print("replay verdict:", replay["verdict"])

strip = cmg.render_strip(result, width=320, height=240, panels=4)
# The grids' clearance of every pose of the path (input units; negative: penetration).
clearance = problem.clearance(result.path)
delta = result.report["setup"]["oracle"]["delta"] / problem.normalization["scale"]

fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), gridspec_kw={"height_ratios": [2, 1]})
top.imshow(strip)
top.set_axis_off()
top.set_title(f"{problem.name}: {len(result.path)} poses, replay {replay['verdict']}")
bottom.plot(np.arange(len(clearance)), clearance, lw=1)
bottom.axhline(-delta, color="r", ls="--", lw=0.8, label="-delta (allowed penetration)")
bottom.set_xlabel("pose")
bottom.set_yscale("symlog", linthresh=delta)  # the tight passage and the free move both show
bottom.set_ylabel("clearance (input units)")
bottom.legend(loc="upper right")
fig.tight_layout()
out.mkdir(parents=True, exist_ok=True)
picture = out / "quickstart.png"
fig.savefig(picture, dpi=100)
print("picture:", picture)
sys.exit(0 if replay["verdict"] == "pass" else 1)
