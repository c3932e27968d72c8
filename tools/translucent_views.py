#!/usr/bin/env python3
"""Several light positions pin a translucent medium down (issue 17, docs/models.md): the reference
renderer's images of a marble sphere (20 mm across) at a fine point spacing with brute-force sums
(--max-spacing 0.25 --max-solid-angle 0, 4 samples per pixel), each times a smooth relative
perturbation of 1.5% (the kind of difference another renderer or a calibration brings), under four
light positions (front, side, top, behind the sphere); fits of sigma_s and sigma_a (eta and g held
at the truth, as in the issue's pbrt-v2 case) from 1, 2 (front and behind) and all 4 images, with
their profile intervals at --model-error 0.02. Prints a markdown table.

    tools/translucent_views.py [--work DIR]       (runs build/matfit, or $MATFIT)"""
import argparse, json, math, os, struct, subprocess, sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
exe = os.environ.get("MATFIT", os.path.join(root, "build", "matfit"))

TRUTH = {"model": "dipole", "eta": 1.5, "g": 0.5, "sigma_s": [2.19, 2.62, 3.0], "sigma_a": [0.0021, 0.0041, 0.0071],
         "b_deg": 20}
LIGHTS = {"front": [30, 20, 40], "side": [-40, 10, 10], "top": [0, 45, 5], "behind": [10, 8, -40]}
SETS = [("1 light (front)", ["front"]), ("2 lights (front, behind)", ["front", "behind"]),
        ("4 lights", ["front", "side", "top", "behind"])]


def scene(light):
    return {"camera": {"type": "perspective", "eye": [0, 0, 60], "look_at": [0, 0, 0], "fov_y_deg": 24,
                       "width": 64, "height": 64},
            "lights": [{"type": "point", "position": light, "intensity": [2000, 2000, 2000]}],
            "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 10}], "unit_mm": 1}


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        fmt = "<" if scale < 0 else ">"
        data = list(struct.unpack(fmt + "%df" % (w * h * 3), f.read(w * h * 12)))
    return w, h, data


def write_pfm(path, w, h, data):
    with open(path, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        f.write(struct.pack("<%df" % len(data), *data))


def perturb(w, h, data, amplitude, seed):
    # 1 + a sin(2 pi k x / W + p) cos(2 pi l y / H + q), other phases per channel (deterministic).
    out = list(data)
    for c in range(3):
        k, l, p, q = 1 + 0.37 * c, 0.8 + 0.29 * c, 1.3 * seed + c, 0.7 * seed + 2 * c
        for y in range(h):
            for x in range(w):
                i = (y * w + x) * 3 + c
                out[i] = data[i] * (1 + amplitude * math.sin(2 * math.pi * k * x / w + p) *
                                    math.cos(2 * math.pi * l * y / h + q))
    return out


def run(*args):
    r = subprocess.run([exe, *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"matfit {' '.join(args)}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="/tmp/matfit_translucent_views")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    truth = os.path.join(a.work, "truth.json")
    json.dump(TRUTH, open(truth, "w"))
    targets = {}
    for n, (name, light) in enumerate(LIGHTS.items()):
        s = os.path.join(a.work, f"{name}.json")
        json.dump(scene(light), open(s, "w"))
        exact = os.path.join(a.work, f"{name}_exact.pfm")
        if not os.path.exists(exact):
            run("render", s, "--material", truth, "-o", exact, "--spp", "4", "--max-spacing", "0.25",
                "--max-solid-angle", "0", "--single-samples", "256")
        w, h, data = read_pfm(exact)
        t = os.path.join(a.work, f"{name}.pfm")
        write_pfm(t, w, h, perturb(w, h, data, 0.015, n + 1))
        targets[name] = (s, t)
    params = ["sigma_s_r", "sigma_s_g", "sigma_s_b", "sigma_a_r", "sigma_a_g", "sigma_a_b"]
    want = dict(zip(params, TRUTH["sigma_s"] + TRUTH["sigma_a"]))
    print("| views | " + " | ".join(params) + " | intervals holding the truth | fit s | profile s |")
    print("|---|" + "---|" * (len(params) + 3))
    for label, names in SETS:
        out = os.path.join(a.work, "fit_" + "_".join(names))
        args = ["fit", *targets[names[0]], "--model", "dipole", "--fix", "eta=1.5", "--fix", "g=0.5",
                "--model-error", "0.02", "--truth", truth, "-q", "--force", "-o", out]
        for n in names[1:]:
            args += ["--view", *targets[n]]
        run(*args)
        r = json.load(open(os.path.join(out, "result.json")))
        cells, held = [], 0
        for p in params:
            v, iv = r["parameters"][p], r["interval"]["parameters"][p]
            lo = iv["low"] if iv["low"] != "unbounded" else None
            hi = iv["high"] if iv["high"] != "unbounded" else None
            held += (lo is None or lo <= want[p]) and (hi is None or want[p] <= hi)
            fmt = lambda x: "unb." if x is None else f"{x:.3g}"
            cells.append(f"{100 * (v - want[p]) / want[p]:+.1f}% [{fmt(lo)}, {fmt(hi)}]")
        print(f"| {label} | " + " | ".join(cells) + f" | {held}/{len(params)} | {r['seconds']:.1f} | "
              f"{r['interval']['seconds']:.1f} |")


if __name__ == "__main__":
    main()
