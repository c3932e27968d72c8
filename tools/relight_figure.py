#!/usr/bin/python3
"""The relighting figure of docs/real-data.md from a tools/relight.sh folder: per photograph the
real photograph, then the Lambertian, Phong and plastic predictions with their differences
(display values x 4; magenta: clipped pixels, left out). Writes OUT/relight.png.

    /usr/bin/python3 tools/relight_figure.py OUT TRAIN

Needs matplotlib (Debian: python3-matplotlib)."""
import csv, os, sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: relight_figure.py OUT TRAIN")
    out, train = sys.argv[1], sys.argv[2]
    with open(os.path.join(out, "relight.csv")) as f:
        rows = list(csv.DictReader(f))
    cols = [("photograph", "phong-{}/target.png", None)]
    for label, model, key in (("Lambertian", "lambertian", "lambertian_error"), ("Phong", "phong", "phong_error"),
                              ("plastic", "plastic", "plastic_error")):
        cols += [(label, model + "-{}/render.png", None), (label + " diff x4", model + "-{}/diff.png", key)]
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(1.9 * len(cols), 2.0 * len(rows)), squeeze=False)
    for r, row in enumerate(rows):
        name = row["photograph"]
        for c, (label, pattern, key) in enumerate(cols):
            ax = axes[r][c]
            ax.imshow(mpimg.imread(os.path.join(out, pattern.format(name))))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(label, fontsize=9)
            if key:
                ax.set_xlabel(f"{float(row[key]):.2e}", fontsize=8)
        fitted = " (fitted)" if name == train else ""
        axes[r][0].set_ylabel(f"{name}{fitted}", fontsize=9)
    fig.tight_layout()
    path = os.path.join(out, "relight.png")
    fig.savefig(path, dpi=60)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
