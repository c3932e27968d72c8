#!/usr/bin/python3
"""Figure 2 of the paper from a `matfit fit` folder: the target, then the best render every K
generations (gen_NNN.png), then the final fit (best.png), in one labelled row. Writes DIR/strip.png.

    /usr/bin/python3 tools/strip.py DIR

Needs matplotlib (Debian: python3-matplotlib)."""
import glob, os, re, sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: strip.py DIR")
    d = sys.argv[1]
    panels = []
    target = os.path.join(d, "target.png")
    if not os.path.exists(target):
        sys.exit(f"strip: {target}: file not found (written by matfit fit --strip)")
    panels.append(("target", target))
    def generation(path):
        return int(re.findall(r"\d+", os.path.basename(path))[0])

    for p in sorted(glob.glob(os.path.join(d, "gen_*.png")), key=generation):
        panels.append((f"generation {generation(p)}", p))
    panels.append(("final fit", os.path.join(d, "best.png")))
    fig, axes = plt.subplots(1, len(panels), figsize=(2.2 * len(panels), 2.6), squeeze=False)
    for ax, (label, path) in zip(axes[0], panels):
        ax.imshow(mpimg.imread(path))
        ax.set_title(label, fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "strip.png"), dpi=110)
    print(f"wrote {os.path.join(d, 'strip.png')}")


if __name__ == "__main__":
    main()
