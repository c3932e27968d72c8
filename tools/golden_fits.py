#!/usr/bin/env python3
"""Golden fits: the refactors of the fit (issue 15 onwards) must not change any fit's result.

Runs a fixed set of fits covering each model and each optimiser family (Phong with ga,
varpro+bobyqa and cmaes; dipole with ga+bobyqa and a point-spacing refinement; a study; a fit
killed and resumed; a normal-map real-photo fit with --fit-exposure) and compares what each wrote,
less what depends on the clock or the machine (seconds, memory, thread count, absolute paths),
with the files recorded in tests/golden/ before the refactor. Byte for byte: the numbers are
written with round-trip precision, so equal text is equal bits.

  tools/golden_fits.py MATFIT [--record]     (ctest: GoldenFits)

The results depend on the processor only through the kernels' runtime dispatch (core/fast_math.h:
the x86-64-v4 and v3 clones give the same bits, the baseline clone has no FMA); the goldens were
recorded on an x86-64-v4 (AVX-512) machine (session 10: the objective's sRGB encoding and the
Phong cache moved to single precision, which moved every fit in its last digits).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GOLDEN = os.path.join(ROOT, "tests", "golden")
BUNNY = os.path.join(ROOT, "scenes", "bunny")
BALL = os.path.join(ROOT, "scenes", "diligent-ball")

# result.json keys that depend on the clock, the machine or where the files are.
VOLATILE = {"seconds", "setup_seconds", "peak_rss_mib", "threads", "scene", "target", "mask"}
# CSV columns that hold seconds.
VOLATILE_COLUMNS = {"seconds", "seconds_mean", "seconds_sd"}


def scrub(value):
    if isinstance(value, dict):
        return {k: scrub(v) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [scrub(v) for v in value]
    return value


def normalise(path):
    name = os.path.basename(path)
    with open(path) as f:
        text = f.read()
    if name.endswith(".json"):
        return json.dumps(scrub(json.loads(text)), indent=1, sort_keys=True) + "\n"
    lines = text.splitlines()
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if h not in VOLATILE_COLUMNS]
    return "".join(",".join(row.split(",")[i] for i in keep) + "\n" for row in lines)


def run(matfit, *args, check=True):
    r = subprocess.run([matfit, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if check and r.returncode != 0:
        sys.exit(f"golden_fits: matfit {' '.join(args)} exited {r.returncode}:\n{r.stdout}")
    return r


def cases(matfit, work):
    """Runs every case; yields (case name, folder it wrote, files to compare)."""
    fit_files = ["material.json", "result.json", "history.csv", "trace.csv"]
    phong_target = os.path.join(work, "phong_target.exr")
    truth = os.path.join(work, "phong_truth.json")
    with open(truth, "w") as f:
        f.write('{"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15}\n')
    scene = os.path.join(BUNNY, "scene.json")
    run(matfit, "render", scene, "--material", truth, "-o", phong_target)
    common = ["--truth", truth, "--quiet", "--force", "--seed", "7"]

    out = os.path.join(work, "phong_ga")
    run(matfit, "fit", scene, phong_target, "--optimizer", "ga", "--generations", "20", "-o", out, *common)
    yield "phong_ga", out, fit_files

    out = os.path.join(work, "phong_varpro")
    run(matfit, "fit", scene, phong_target, "--optimizer", "varpro+bobyqa", "-o", out, *common)
    yield "phong_varpro", out, fit_files

    out = os.path.join(work, "phong_cmaes")
    run(matfit, "fit", scene, phong_target, "--optimizer", "cmaes", "--max-evaluations", "300", "-o", out, *common)
    yield "phong_cmaes", out, fit_files

    # Killed after a few generations, then resumed: must end as the uninterrupted phong_ga.
    out = os.path.join(work, "phong_resumed")
    p = subprocess.Popen([matfit, "fit", scene, phong_target, "--optimizer", "ga", "--generations", "20", "-o", out,
                          *common], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = os.path.join(out, "checkpoint.json")
    deadline = time.time() + 60
    while time.time() < deadline and p.poll() is None:
        try:
            with open(ckpt) as f:
                if json.load(f).get("ga", {}).get("generation", 0) >= 3:
                    break
        except (OSError, ValueError):
            pass
        time.sleep(0.01)
    if p.poll() is None:
        p.send_signal(signal.SIGKILL)
    p.wait()
    run(matfit, "fit", "--resume", out, "--quiet")
    yield "phong_ga", out, fit_files  # the same golden as the uninterrupted fit

    # Dipole: skin1, whose diffusion length (0.68 mm) asks for a finer point spacing than the fit's 1 mm.
    dipole_scene = os.path.join(BUNNY, "translucent.json")
    dipole_truth = os.path.join(work, "skin1.json")
    with open(dipole_truth, "w") as f:
        f.write('{"preset": "skin1", "eta": 1.4, "g": 0.3, "b_deg": 15}\n')
    dipole_target = os.path.join(work, "dipole_target.exr")
    run(matfit, "render", dipole_scene, "--material", dipole_truth, "-o", dipole_target)
    out = os.path.join(work, "dipole_ga_bobyqa")
    run(matfit, "fit", dipole_scene, dipole_target, "--model", "dipole", "--optimizer", "ga+bobyqa", "--generations",
        "4", "--population", "16", "--max-evaluations", "0", "-o", out, "--truth", dipole_truth,
        "--quiet", "--force", "--seed", "3")
    yield "dipole_ga_bobyqa", out, fit_files

    out = os.path.join(work, "study")
    run(matfit, "study", scene, "--truth", truth, "--sweep", "population=8,16", "--repeats", "2", "--generations", "5",
        "--seed", "11", "-o", out, "--force")
    yield "study", out, ["study.csv", "summary.csv"]

    # A real photograph on a normal map, exposure unknown.
    ball_scene = os.path.join(work, "ball.json")
    run(matfit, "import-diligent", BALL, "--image", "052", "-o", ball_scene)
    out = os.path.join(work, "ball_exposure")
    run(matfit, "fit", ball_scene, os.path.join(BALL, "052.png"), "--target-encoding", "linear", "--fit-exposure",
        "--quiet", "--force", "-o", out)
    yield "ball_exposure", out, fit_files


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: tools/golden_fits.py MATFIT [--record]")
    matfit = os.path.abspath(sys.argv[1])
    record = "--record" in sys.argv[2:]
    work = tempfile.mkdtemp(prefix="matfit_golden_")
    failures = 0
    checked = 0
    try:
        for name, folder, files in cases(matfit, work):
            for f in files:
                got = normalise(os.path.join(folder, f))
                want_path = os.path.join(GOLDEN, name, f)
                if record:
                    os.makedirs(os.path.dirname(want_path), exist_ok=True)
                    with open(want_path, "w") as out:
                        out.write(got)
                    continue
                checked += 1
                with open(want_path) as g:
                    want = g.read()
                if got != want:
                    failures += 1
                    print(f"golden_fits: {os.path.relpath(folder, work)}/{f} differs from tests/golden/{name}/{f}")
                    for a, b in zip(want.splitlines(), got.splitlines()):
                        if a != b:
                            print(f"  golden: {a}\n  now:    {b}")
                            break
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if record:
        print(f"golden_fits: recorded into {os.path.relpath(GOLDEN, ROOT)}")
        return 0
    print(f"golden_fits: {checked - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
