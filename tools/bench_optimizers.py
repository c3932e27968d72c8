#!/usr/bin/env python3
"""Head-to-head of matfit's optimisers (docs/optimizers.md): every method on four held-fixed cases,
several seeds, equal evaluation budgets. Each case's target is rendered once by `matfit render`
(linear EXR, noise-free) from a known material; every fit reports its percent error per
parameter against it, and its trace.csv when the first mean parameter error <= 1% was reached
(objective evaluations and seconds of search). Prints markdown tables; raw results go to
WORK/results.json.

    tools/bench_optimizers.py [--seeds N] [--budgets 500,2000,8000] [--cases a,b] [--methods a,b]
                              [--work DIR]

Cases: phong-bunny, phong-sphere, plastic-bunny, marble-bunny, skin1-buddha. Methods: ga, cmaes, de,
bobyqa, nelder-mead, ga+bobyqa, cmaes+bobyqa, de+bobyqa, and for Phong and plastic varpro,
varpro+bobyqa. The GA runs
as many generations as the budget allows (--generations is raised); the local methods start from
the paper's Table 2 point, so their result does not depend on the seed. Runs build/matfit (or
$MATFIT)."""
import argparse, json, os, statistics, subprocess, sys, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
exe = os.environ.get("MATFIT", os.path.join(root, "build", "matfit"))

CASES = {
    "phong-bunny": ("phong", "scenes/bunny/scene.json", {"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15}),
    "phong-sphere": ("phong", "scenes/sphere/three_lights.json",
                     {"model": "phong", "kd": [0.6, 0.3, 0.2], "ks": 0.4, "b_deg": 12}),
    # A glossy red plastic (issue 16), ks searched.
    "plastic-bunny": ("plastic", "scenes/bunny/scene.json",
                      {"model": "plastic", "kd": [0.55, 0.3, 0.15], "alpha": 0.12, "eta": 1.6, "ks": 0.8}),
    # The paper's Table 3 marble.
    "marble-bunny": ("dipole", "scenes/bunny/translucent.json",
                     {"model": "dipole", "eta": 1.5, "g": 0.5, "sigma_s": [2.19, 2.62, 3.0],
                      "sigma_a": [0.0021, 0.0041, 0.0071], "b_deg": 20}),
    # Jensen 2001's skin1 with a forward-scattering g and the paper's eta, b.
    "skin1-buddha": ("dipole", "scenes/buddha/translucent.json",
                     {"model": "dipole", "preset": "skin1", "eta": 1.4, "g": 0.3, "b_deg": 15}),
}
GLOBAL = ["ga", "cmaes", "de", "bobyqa", "nelder-mead", "ga+bobyqa", "cmaes+bobyqa", "de+bobyqa"]
VARPRO = ["varpro", "varpro+bobyqa"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budgets", default="500,2000,8000")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--methods", default=",".join(GLOBAL + VARPRO))
    ap.add_argument("--work", default="/tmp/matfit_bench_optimizers")
    a = ap.parse_args()
    budgets = [int(b) for b in a.budgets.split(",")]
    os.makedirs(a.work, exist_ok=True)
    rows = []
    for case in a.cases.split(","):
        model, scene, truth = CASES[case]
        scene = os.path.join(root, scene)
        cdir = os.path.join(a.work, case)
        os.makedirs(cdir, exist_ok=True)
        truth_path = os.path.join(cdir, "truth.json")
        json.dump(truth, open(truth_path, "w"))
        target = os.path.join(cdir, "target.exr")
        if not os.path.exists(target):
            subprocess.run([exe, "render", scene, "--material", truth_path, "-o", target], check=True, capture_output=True)
        for method in a.methods.split(","):
            if method in VARPRO and model not in ("phong", "plastic"):
                continue
            local_only = method in ("bobyqa", "nelder-mead")
            for budget in budgets:
                for seed in range(1, (1 if local_only else a.seeds) + 1):
                    out = os.path.join(cdir, f"{method}_{budget}_{seed}")
                    cmd = [exe, "fit", scene, target, "--model", model, "-o", out, "--force", "--truth", truth_path, "-q",
                           "--progress-every", "0", "--optimizer", method, "--max-evaluations", str(budget),
                           "--seed", str(seed), "--generations", "100000"]
                    t0 = time.time()
                    p = subprocess.run(cmd, capture_output=True, text=True)
                    wall = time.time() - t0
                    if p.returncode != 0:
                        print(f"{case} {method} {budget} {seed}: exit {p.returncode}: {p.stdout[-300:]}", file=sys.stderr)
                        continue
                    r = json.load(open(os.path.join(out, "result.json")))
                    to1 = reach_one_percent(os.path.join(out, "trace.csv"), r["truth"])
                    rows.append({"to1_evals": to1[0], "to1_seconds": to1[1],"case": case, "method": method, "budget": budget, "seed": seed, "wall": wall,
                                 "evaluations": r["evaluations"], "image_error": r["final_error"],
                                 "percent_error": r["percent_error"], "mean": r["mean_percent_error"]})
                    print(f"{case:13s} {method:14s} {budget:5d} seed {seed:2d}: mean {r['mean_percent_error']:9.3f}% "
                          f"worst {max(r['percent_error'].values()):9.3f}%  {r['evaluations']} evals  {wall:.1f} s",
                          file=sys.stderr, flush=True)
    json.dump(rows, open(os.path.join(a.work, "results.json"), "w"), indent=1)
    report(rows, budgets)


def reach_one_percent(trace_path, truth):
    """(objective evaluations, seconds) at which the best so far first has a mean parameter error
    <= 1% (trace.csv: every improvement; seconds from the start of the search), or (None, None)."""
    if not os.path.exists(trace_path):
        return None, None
    lines = open(trace_path).read().split("\n")
    head = lines[0].split(",")
    for line in lines[1:]:
        if not line:
            continue
        v = dict(zip(head, line.split(",")))
        errs = [100 * abs(float(v[k]) - t) / abs(t) for k, t in truth.items() if t != 0 and k in v]
        if errs and sum(errs) / len(errs) <= 1:
            return int(v["evaluation"]), float(v["seconds"])
    return None, None


def report(rows, budgets):
    med = statistics.median
    for case in dict.fromkeys(r["case"] for r in rows):
        print(f"\n### {case}\n")
        print("| budget | method | median of mean % error | worst % error (any parameter, any seed) | seeds <= 1% mean | "
              "median image error | median evaluations | median wall s | median evaluations to 1% | median s to 1% |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for budget in budgets:
            for method in dict.fromkeys(r["method"] for r in rows if r["case"] == case):
                rs = [r for r in rows if r["case"] == case and r["method"] == method and r["budget"] == budget]
                if not rs:
                    continue
                worst = max(max(r["percent_error"].values()) for r in rs)
                ok = sum(r["mean"] <= 1 for r in rs)
                reached = [r for r in rs if r.get("to1_evals") is not None]
                # A median over all seeds: more than half unreached means "not reached".
                if len(reached) * 2 > len(rs):
                    e1 = f"{med([r['to1_evals'] for r in reached] + [float('inf')] * (len(rs) - len(reached))):.0f}"
                    s1 = f"{med([r['to1_seconds'] for r in reached] + [float('inf')] * (len(rs) - len(reached))):.2f}"
                else:
                    e1 = s1 = "not reached"
                print(f"| {budget} | {method} | {med([r['mean'] for r in rs]):.3g} | {worst:.3g} | {ok}/{len(rs)} | "
                      f"{med([r['image_error'] for r in rs]):.3g} | {med([r['evaluations'] for r in rs]):.0f} | "
                      f"{med([r['wall'] for r in rs]):.2f} | {e1} | {s1} |")
        rs2 = [r for r in rows if r["case"] == case and r["budget"] == 2000]
        if rs2:
            params = list(rs2[0]["percent_error"])
            print(f"\nPer parameter at budget 2000 (median / worst % error over the seeds):\n")
            print("| method | " + " | ".join(params) + " |")
            print("|---|" + "---|" * len(params))
            for method in dict.fromkeys(r["method"] for r in rs2):
                rs = [r for r in rs2 if r["method"] == method]
                cells = [f"{med([r['percent_error'][k] for r in rs]):.2g} / {max(r['percent_error'][k] for r in rs):.2g}"
                         for k in params]
                print(f"| {method} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
