#!/usr/bin/env python3
"""Several light positions pin a translucent medium down (issue 17, docs/models.md): the reference
renderer's images of a marble sphere (20 mm across) and of the Stanford bunny (30 mm tall) at a
fine point spacing with brute-force sums (--max-spacing 0.25 --max-solid-angle 0, 4 samples per
pixel), each times a smooth relative perturbation of 1.5% (the kind of difference another renderer
or a calibration brings), under four light positions (front, side, top, behind the object); fits
of sigma_s and sigma_a (eta and g held at the truth, as in the issue's pbrt-v2 case) from 1, 2
(front and behind) and all 4 images, with their profile intervals at --model-error 0.02. Prints a
markdown table per object.

    tools/translucent_views.py [--work DIR] [--case sphere|bunny|both]   (runs build/matfit, or $MATFIT)"""
import argparse, json, math, os, struct, subprocess, sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
exe = os.environ.get("MATFIT", os.path.join(root, "build", "matfit"))

TRUTH = {"model": "dipole", "eta": 1.5, "g": 0.5, "sigma_s": [2.19, 2.62, 3.0], "sigma_a": [0.0021, 0.0041, 0.0071],
         "b_deg": 20}
LIGHTS = {"front": [30, 20, 40], "side": [-40, 10, 10], "top": [0, 45, 5], "behind": [10, 8, -40]}
# The bunny (scenes/bunny, 0.15 scene units tall) at 200 mm a unit: 30 mm, 3.5 diffusion lengths of
# the marble (1 / sigma_tr = 8.5 mm), so that light shows through; lights about 0.45 units away.
BUNNY_LIGHTS = {"front": [0.2, 0.3, 0.45], "side": [-0.45, 0.15, 0.05], "top": [-0.02, 0.55, 0.05],
                "behind": [0.05, 0.2, -0.45]}
SETS = [("1 light (front)", ["front"]), ("2 lights (front, behind)", ["front", "behind"]),
        ("4 lights", ["front", "side", "top", "behind"])]


def scene(light):
    return {"camera": {"type": "perspective", "eye": [0, 0, 60], "look_at": [0, 0, 0], "fov_y_deg": 24,
                       "width": 64, "height": 64},
            "lights": [{"type": "point", "position": light, "intensity": [2000, 2000, 2000]}],
            "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 10}], "unit_mm": 1}


def bunny_scene(light):
    return {"camera": {"type": "perspective", "eye": [-0.017, 0.13, 0.45], "look_at": [-0.017, 0.108, 0.0],
                       "fov_y_deg": 24, "width": 64, "height": 64},
            "lights": [{"type": "point", "position": light, "intensity": [0.16, 0.16, 0.16]}],
            "shapes": [{"type": "mesh", "file": os.path.join(root, "scenes", "bunny", "bunny_res2.ply")}],
            "unit_mm": 200}


# Per object: its scene, lights and the fit's settings. The bunny's fits sample pixels as the
# targets do (4 samples: its silhouette is a large part of 64 x 64 pixels) and space the points at
# 0.5 mm: with the defaults (1 sample, 1 mm) the fit path's image of the true material is 4-8% RMS
# off the brute-force render, more than --model-error allows (docs/models.md).
CASES = {"sphere": (scene, LIGHTS, []), "bunny": (bunny_scene, BUNNY_LIGHTS, ["--spp", "4", "--max-spacing", "0.5"])}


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
    ap.add_argument("--case", choices=["sphere", "bunny", "both"], default="both")
    a = ap.parse_args()
    for case in (["sphere", "bunny"] if a.case == "both" else [a.case]):
        print(f"\n{case}:\n")
        run_case(case, os.path.join(a.work, case))


def run_case(case, work):
    make_scene, lights, fit_args = CASES[case]
    os.makedirs(work, exist_ok=True)
    truth = os.path.join(work, "truth.json")
    json.dump(TRUTH, open(truth, "w"))
    targets = {}
    for n, (name, light) in enumerate(lights.items()):
        s = os.path.join(work, f"{name}.json")
        json.dump(make_scene(light), open(s, "w"))
        exact = os.path.join(work, f"{name}_exact.pfm")
        if not os.path.exists(exact):
            run("render", s, "--material", truth, "-o", exact, "--spp", "4", "--max-spacing", "0.25",
                "--max-solid-angle", "0", "--single-samples", "256")
        w, h, data = read_pfm(exact)
        t = os.path.join(work, f"{name}.pfm")
        write_pfm(t, w, h, perturb(w, h, data, 0.015, n + 1))
        targets[name] = (s, t)
    params = ["sigma_s_r", "sigma_s_g", "sigma_s_b", "sigma_a_r", "sigma_a_g", "sigma_a_b"]
    want = dict(zip(params, TRUTH["sigma_s"] + TRUTH["sigma_a"]))
    print("| views | " + " | ".join(params) + " | intervals holding the truth | fit s | profile s |")
    print("|---|" + "---|" * (len(params) + 3))
    for label, names in SETS:
        out = os.path.join(work, "fit_" + "_".join(names))
        args = ["fit", *targets[names[0]], "--model", "dipole", "--fix", "eta=1.5", "--fix", "g=0.5",
                "--model-error", "0.02", "--truth", truth, "-q", "--force", *fit_args, "-o", out]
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
