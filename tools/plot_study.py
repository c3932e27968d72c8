#!/usr/bin/python3
"""Figure 1 of the paper from a `matfit study` folder: for each swept GA parameter, the mean
percent error of the fitted parameters (error bars: the standard deviation over the repeats) and
the fit time against the parameter's value. Writes DIR/figure1.png and DIR/figure1.svg.

    /usr/bin/python3 tools/plot_study.py DIR

Needs matplotlib (Debian: python3-matplotlib, installed by scripts/install-deps.sh)."""
import csv, os, sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_study.py DIR")
    d = sys.argv[1]
    path = os.path.join(d, "summary.csv")
    if not os.path.exists(path):
        sys.exit(f"plot_study: {path}: file not found (run matfit study first)")
    rows = list(csv.DictReader(open(path)))
    sweeps = [s for s in dict.fromkeys(r["sweep"] for r in rows) if s != "none"]
    if not sweeps:
        sys.exit(f"plot_study: {path}: no swept parameter to plot")
    fig, axes = plt.subplots(len(sweeps), 2, figsize=(9, 3 * len(sweeps)), squeeze=False)
    for i, s in enumerate(sweeps):
        rs = sorted((r for r in rows if r["sweep"] == s), key=lambda r: float(r["value"]))
        x = [float(r["value"]) for r in rs]
        n = rs[0]["fits"]
        ax = axes[i][0]
        ax.errorbar(x, [float(r["mean_percent_error"]) for r in rs], yerr=[float(r["mean_percent_error_sd"]) for r in rs],
                    marker="o", capsize=3)
        ax.set_xlabel(s)
        ax.set_ylabel("mean % error of the parameters")
        ax.set_title(f"accuracy against {s} ({n} fits each)")
        ax.grid(alpha=0.3)
        ax = axes[i][1]
        ax.errorbar(x, [float(r["seconds_mean"]) for r in rs], yerr=[float(r["seconds_sd"]) for r in rs], marker="s",
                    color="tab:orange", capsize=3)
        ax.set_xlabel(s)
        ax.set_ylabel("seconds per fit")
        ax.set_title(f"time against {s}")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(d, f"figure1.{ext}"), dpi=120)
    print(f"wrote {os.path.join(d, 'figure1.png')} and .svg")


if __name__ == "__main__":
    main()
