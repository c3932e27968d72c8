#!/usr/bin/env python3
"""How a fit's cost grows with pixels, triangles, lights and views (issue 20; docs/performance.md).

Runs `matfit fit` on variants of the shipped bunny scenes and reads result.json: the set-up
(`setup_seconds`: rays, tables), the search's seconds per evaluation, the tables' size
(`cache_mib`) and the process's peak RSS (`peak_rss_mib`). The targets are Phong renders of each
variant (cheap at any size): the cost of a translucent fit's set-up and candidates does not depend
on what the target shows. Writes OUTDIR/scaling.csv and OUTDIR/scaling.png (log-log, with the
fitted slope of each series).

  tools/scaling.py MATFIT OUTDIR [--quick]     (make scaling; about a minute and a half on 2 cores)
  tools/scaling.py --plot CSV PNG              (the figure again from a CSV)

--quick leaves out the 1024x1024 fits (the translucent one about 20 seconds). The
figure needs matplotlib (Debian's python3-matplotlib: /usr/bin/python3).
"""
import csv
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUNNY = os.path.join(ROOT, "scenes", "bunny")
PHONG = '{"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15}'


def read_ply(path):
    """Vertices and triangles of an ASCII PLY (the shipped bunny)."""
    with open(path) as f:
        header, counts, props = [], {}, {}
        current = None
        for line in f:
            header.append(line)
            w = line.split()
            if w[0] == "element":
                current = w[1]
                counts[current] = int(w[2])
                props[current] = []
            elif w[0] == "property":
                props[current].append(w[-1])
            elif w[0] == "end_header":
                break
        verts = []
        for _ in range(counts["vertex"]):
            v = f.readline().split()
            verts.append(tuple(float(x) for x in v[:3]))
        faces = []
        for _ in range(counts["face"]):
            v = f.readline().split()
            n = int(v[0])
            idx = [int(x) for x in v[1:1 + n]]
            for k in range(1, n - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))
    return verts, faces


def subdivide(verts, faces):
    """Midpoint subdivision: every triangle into four, the same surface with 4x the triangles."""
    verts = list(verts)
    mid = {}

    def m(a, b):
        key = (a, b) if a < b else (b, a)
        if key not in mid:
            pa, pb = verts[a], verts[b]
            verts.append(tuple((x + y) / 2 for x, y in zip(pa, pb)))
            mid[key] = len(verts) - 1
        return mid[key]

    out = []
    for a, b, c in faces:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return verts, out


def write_ply(path, verts, faces):
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(verts)}\nproperty float x\nproperty float y\n"
                f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
        for v in verts:
            f.write("%.7g %.7g %.7g\n" % v)
        for t in faces:
            f.write("3 %d %d %d\n" % t)


def run(matfit, *args):
    r = subprocess.run([matfit, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit(f"scaling: matfit {' '.join(args)} exited {r.returncode}:\n{r.stdout}")


def rotated_lights(lights, degrees):
    """The lights turned about the vertical axis (views of the same object under other lights)."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    out = []
    for light in lights:
        light = dict(light)
        x, y, z = light["position"]
        light["position"] = [c * x + s * z, y, -s * x + c * z]
        out.append(light)
    return out


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--plot":
        with open(sys.argv[2]) as f:
            rows = [{k: (v if k in ("series", "model") else float(v)) for k, v in r.items()} for r in csv.DictReader(f)]
        plot(rows, sys.argv[3])
        return
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    matfit, outdir = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    quick = "--quick" in sys.argv[3:]
    os.makedirs(outdir, exist_ok=True)
    with open(os.path.join(BUNNY, "translucent.json")) as f:
        base = json.load(f)
    base["shapes"][0]["file"] = os.path.join(BUNNY, base["shapes"][0]["file"])
    phong = os.path.join(outdir, "phong.json")
    with open(phong, "w") as f:
        f.write(PHONG)

    verts, faces = read_ply(os.path.join(BUNNY, "bunny_res2.ply"))
    meshes = {len(faces): base["shapes"][0]["file"]}
    for _ in range(2):
        verts, faces = subdivide(verts, faces)
        path = os.path.join(outdir, f"bunny_{len(faces)}.ply")
        write_ply(path, verts, faces)
        meshes[len(faces)] = path

    def scene(name, size=256, lights=3, mesh=None, turn=0):
        s = json.loads(json.dumps(base))
        s["camera"]["width"] = s["camera"]["height"] = size
        pool = s["lights"] + [{"type": "point", "position": [-0.3, 0.5, -0.3], "intensity": [0.4, 0.4, 0.4]}]
        s["lights"] = rotated_lights(pool[:lights], turn)
        if mesh:
            s["shapes"][0]["file"] = mesh
        path = os.path.join(outdir, name + ".json")
        with open(path, "w") as f:
            json.dump(s, f)
        target = os.path.join(outdir, name + ".exr")
        run(matfit, "render", path, "--material", phong, "-o", target)
        return path, target

    # A translucent GA fit of 3 generations of 16 (49 evaluations, batched as in the paper's
    # settings), one Phong and one plastic fit of the paper's size for the pixel axis.
    search = ["--optimizer", "ga", "--population", "16", "--generations", "3", "--no-profile", "-q", "--force"]
    rows = []

    def fit(series, x, model, views):
        out = os.path.join(outdir, f"fit_{series}_{model}_{x}")
        args = ["fit"]
        if len(views) == 1:
            args += list(views[0])
        else:
            for v in views:
                args += ["--view", *v]
        run(matfit, *args, "--model", model, "-o", out, *search)
        with open(os.path.join(out, "result.json")) as f:
            res = json.load(f)
        row = {"series": series, "x": x, "model": model, "pixels": res["pixels"],
               "setup_s": res["setup_seconds"], "per_evaluation_ms": 1e3 * res["seconds"] / res["evaluations"],
               "cache_mib": res.get("cache_mib", 0), "peak_rss_mib": res["peak_rss_mib"]}
        rows.append(row)
        print("scaling: %-9s %-7s x=%-6d pixels %7d  set-up %7.2f s  %8.2f ms/evaluation  tables %7.1f MiB  "
              "peak RSS %7.0f MiB" % (series, model, x, row["pixels"], row["setup_s"], row["per_evaluation_ms"],
                                      row["cache_mib"], row["peak_rss_mib"]), flush=True)

    for size in ([128, 256, 512] if quick else [128, 256, 512, 1024]):
        view = scene(f"size{size}", size=size)
        fit("pixels", size, "dipole", [view])
        for model in ("phong", "plastic"):
            fit("pixels", size, model, [view])
    for n in (1, 2, 3, 4):
        fit("lights", n, "dipole", [scene(f"lights{n}", lights=n)])
    for tris, mesh in sorted(meshes.items()):
        fit("triangles", tris, "dipole", [scene(f"tris{tris}", mesh=mesh)])
    views = [scene(f"view{v}", turn=t) for v, t in enumerate((0, 100, -100))]
    for n in (1, 2, 3):
        fit("views", n, "dipole", views[:n])

    with open(os.path.join(outdir, "scaling.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    plot(rows, os.path.join(outdir, "scaling.png"))


def slope(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    den = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / den if den > 0 else float("nan")


def plot(rows, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("scaling: no matplotlib: wrote the CSV only")
        return
    panels = [("pixels", "object pixels", "pixels"), ("triangles", "triangles", "x"), ("lights", "lights", "x"),
              ("views", "views", "x")]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4))
    for ax, (series, label, xkey) in zip(axes, panels):
        for model, style in (("dipole", "o-"), ("phong", "s--"), ("plastic", "^--")):
            sel = [r for r in rows if r["series"] == series and r["model"] == model]
            if len(sel) < 2:
                continue
            xs = [r[xkey] for r in sel]
            for key, name in (("setup_s", "set-up s"), ("per_evaluation_ms", "ms / evaluation"),
                              ("peak_rss_mib", "peak RSS MiB")):
                if model != "dipole" and key != "per_evaluation_ms":
                    continue
                ys = [max(r[key], 1e-6) for r in sel]
                ax.loglog(xs, ys, style, label=f"{model} {name} (slope {slope(xs, ys):.2f})")
        ax.set_xlabel(label)
        ax.set_title(f"growth with {series}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"scaling: wrote {path}")


if __name__ == "__main__":
    main()
