#!/usr/bin/env python3
"""Fits the demo bunny with several seeds and prints the median and worst percent error per
parameter (docs/models.md, "What the paper's GA achieves"). Usage:
    tools/phong_seeds.py [--seeds N] [extra matfit fit flags...]
Needs build/matfit; writes into /tmp/matfit_phong_seeds."""
import json, os, statistics, subprocess, sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
exe = os.path.join(root, "build", "matfit")
args = sys.argv[1:]
seeds = 10
if args[:1] == ["--seeds"]:
    seeds, args = int(args[1]), args[2:]
work = "/tmp/matfit_phong_seeds"
os.makedirs(work, exist_ok=True)
scene = os.path.join(root, "scenes", "bunny", "scene.json")
truth = os.path.join(work, "truth.json")
json.dump({"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15}, open(truth, "w"))
target = os.path.join(work, "target.exr")
subprocess.run([exe, "render", scene, "--material", truth, "-o", target], check=True, capture_output=True)
errs, secs = {}, []
for s in range(1, seeds + 1):
    out = os.path.join(work, f"seed{s}")
    subprocess.run([exe, "fit", scene, target, "-o", out, "--force", "--truth", truth, "--seed", str(s), "-q",
                    "--progress-every", "0"] + args, check=True, capture_output=True)
    r = json.load(open(os.path.join(out, "result.json")))
    secs.append(r["seconds"])
    for k, v in r["percent_error"].items():
        errs.setdefault(k, []).append(v)
print(f"{seeds} seeds, flags: {' '.join(args) or '(paper defaults)'}; median fit time {statistics.median(secs):.2f} s")
print("| parameter | median % error | worst % error |")
print("|---|---|---|")
for k, v in errs.items():
    print(f"| {k} | {statistics.median(v):.2f} | {max(v):.2f} |")
