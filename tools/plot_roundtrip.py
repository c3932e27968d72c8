#!/usr/bin/python3
"""The Blender round trip as a figure (docs/export.md): per model, matfit's render, Cycles' render of
the exported scene, and their relative difference (Cycles - matfit) / matfit in false colour, from
the folder tools/blender_roundtrip.sh wrote. Writes OUT/roundtrip.png.

    /usr/bin/python3 tools/plot_roundtrip.py OUT

Needs matplotlib (Debian: python3-matplotlib)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np


def linear(png):
    v = mpimg.imread(png)[..., :3].astype(np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_roundtrip.py OUT")
    out = sys.argv[1]
    rows = list(csv.DictReader(open(os.path.join(out, "roundtrip.csv"))))
    fig, axes = plt.subplots(len(rows), 3, figsize=(9.6, 2.6 * len(rows)), squeeze=False)
    for r, row in enumerate(rows):
        d = os.path.join(out, row["model"], "compare")
        ours, cycles = mpimg.imread(os.path.join(d, "render.png")), mpimg.imread(os.path.join(d, "target.png"))
        a, b = linear(os.path.join(d, "render.png")).mean(-1), linear(os.path.join(d, "target.png")).mean(-1)
        rel = np.where(a > 2e-3, (b - a) / np.maximum(a, 1e-6), np.nan)
        axes[r][0].imshow(ours)
        axes[r][1].imshow(cycles)
        im = axes[r][2].imshow(rel, cmap="RdBu_r", vmin=-0.2, vmax=0.2)
        axes[r][0].set_ylabel("%s\nrelative RMS %s%%" % (row["model"], row["relative_rms_percent"]), fontsize=9)
        for c in range(3):
            axes[r][c].set_xticks([])
            axes[r][c].set_yticks([])
        if r == 0:
            axes[r][0].set_title("matfit", fontsize=10)
            axes[r][1].set_title("Blender Cycles (export)", fontsize=10)
            axes[r][2].set_title("(Cycles - matfit) / matfit", fontsize=10)
        fig.colorbar(im, ax=axes[r][2], fraction=0.046, pad=0.04)
    fig.tight_layout()
    path = os.path.join(out, "roundtrip.png")
    fig.savefig(path, dpi=90)
    print("plot_roundtrip: wrote " + path)


main()
