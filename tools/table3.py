#!/usr/bin/env python3
"""The paper's Table 3 from a `matfit fit` (or demo) folder: the best individual's parameters at
generations 0, 10, ..., the last, and their percent error against the truth at the last
generation (the GA's own result, before any local stage). Prints markdown.

    tools/table3.py FITDIR TRUTH.json"""
import csv, json, sys


def truth_values(path):
    t = json.load(open(path))
    out = {}
    for k, v in t.items():
        if isinstance(v, list) and len(v) == 3:
            for c, x in zip("rgb", v):
                out[f"{k}_{c}"] = x
        elif isinstance(v, (int, float)):
            out[k] = v
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: table3.py FITDIR TRUTH.json")
    rows = list(csv.DictReader(open(f"{sys.argv[1]}/history.csv")))
    truth = truth_values(sys.argv[2])
    last = len(rows) - 1
    gens = sorted(set(list(range(0, last + 1, 10)) + [last]))
    params = [k for k in rows[0] if k not in ("generation", "evaluations", "seconds", "best_error", "mean_error") and k in truth]
    print("| parameter | truth | " + " | ".join(f"gen {g}" for g in gens) + f" | % error at gen {last} |")
    print("|---|---|" + "---|" * len(gens) + "---|")
    for p in params:
        cells = [f"{float(rows[g][p]):.4g}" for g in gens]
        err = 100 * abs(float(rows[last][p]) - truth[p]) / abs(truth[p]) if truth[p] else float("nan")
        print(f"| {p} | {truth[p]:.4g} | " + " | ".join(cells) + f" | {err:.3g} |")


if __name__ == "__main__":
    main()
