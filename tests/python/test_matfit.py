"""The Python module (docs/python.md) against the CLI and known answers."""
import _thread
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import matfit
from conftest import MATFIT, SCENES

TRUTH = {"model": "phong", "kd": [0.6, 0.3, 0.2], "ks": 0.4, "b_deg": 12}


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return data[::-1]  # PFM rows run bottom to top


def test_render_is_the_clis_render(tmp_path, sphere_scene):
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(sphere_scene))
    subprocess.run([MATFIT, "render", str(scene_file), "--material", json.dumps(TRUTH), "-o",
                    str(tmp_path / "cli.pfm")], check=True, capture_output=True)
    image = matfit.render(str(scene_file), TRUTH)
    assert image.dtype == np.float32 and image.shape == (40, 48, 3)
    np.testing.assert_array_equal(image, read_pfm(tmp_path / "cli.pfm"))
    # A dict scene is the same scene; ambient replaces the scene's.
    np.testing.assert_array_equal(matfit.render(sphere_scene, TRUTH), image)
    lit = matfit.render(sphere_scene, TRUTH, ambient=(0.1, 0.1, 0.1))
    assert (lit >= image).all() and lit.sum() > image.sum()


def test_fit_from_an_array_recovers_the_material(sphere_scene):
    target = matfit.render(sphere_scene, TRUTH)
    r = matfit.fit(sphere_scene, target, model="phong", seed=3)
    for name, want in (("kd_r", 0.6), ("kd_g", 0.3), ("kd_b", 0.2), ("ks", 0.4), ("b_deg", 12)):
        assert abs(r.parameters[name] - want) <= 1e-3 * want, name
    assert r.material["model"] == "phong" and abs(r.material["ks"] - 0.4) < 1e-3
    assert r.final_error < 1e-10 and r.evaluations > 0 and r.seconds > 0
    assert set(r.intervals) >= {"kd_r", "ks", "b_deg"} and r.intervals["ks"]["low"] <= 0.4 <= r.intervals["ks"]["high"]
    d = r.to_dict()
    assert d["parameters"] == r.parameters and d["stop_reason"] == r.stop_reason
    # The fitted material renders again, and the same seed gives the same fit.
    assert np.abs(matfit.render(sphere_scene, r.material) - target).max() < 1e-3
    assert matfit.fit(sphere_scene, target, model="phong", seed=3).parameters == r.parameters


def test_fit_matches_the_cli(tmp_path, sphere_scene):
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(sphere_scene))
    subprocess.run([MATFIT, "render", str(scene_file), "--material", json.dumps(TRUTH), "-o",
                    str(tmp_path / "t.exr")], check=True, capture_output=True)
    subprocess.run([MATFIT, "fit", str(scene_file), str(tmp_path / "t.exr"), "--optimizer", "ga", "--generations",
                    "5", "--seed", "9", "--no-profile", "-q", "-o", str(tmp_path / "cli")], check=True,
                   capture_output=True)
    cli = json.loads((tmp_path / "cli" / "result.json").read_text())
    py = matfit.fit(str(scene_file), str(tmp_path / "t.exr"), optimizer="ga", generations=5, seed=9, no_profile=True)
    assert py.parameters == cli["parameters"] and py.evaluations == cli["evaluations"]
    assert py.intervals is None


def test_callback_sees_progress_and_can_stop_the_fit(sphere_scene):
    target = matfit.render(sphere_scene, TRUTH)
    calls = []

    def callback(evaluations, best_error, best, elapsed):
        calls.append((evaluations, best_error, dict(best), elapsed))
        return len(calls) < 3

    r = matfit.fit(sphere_scene, target, optimizer="ga", generations=40, no_profile=True, callback=callback)
    assert len(calls) == 3 and r.stop_reason == "interrupted"
    assert r.evaluations < 40 * 40
    ev, err, best, elapsed = calls[-1]
    assert isinstance(ev, int) and ev > 0 and err > 0 and elapsed > 0
    assert set(best) == {"kd_r", "kd_g", "kd_b", "ks", "b_deg"}
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)
    assert [c[1] for c in calls] == sorted((c[1] for c in calls), reverse=True)  # best so far only improves


def test_callback_counts_the_images_every_stage_evaluates(sphere_scene):
    target = matfit.render(sphere_scene, TRUTH)
    # The GA then BOBYQA: every evaluation is one image, as the result counts them.
    calls = []
    r = matfit.fit(sphere_scene, target, optimizer="ga+bobyqa", generations=5, no_profile=True,
                   callback=lambda *a: calls.append(a))
    assert calls[-1][0] == r.evaluations
    assert abs(calls[-1][1] - r.final_error) <= 1e-12 + 1e-6 * r.final_error
    # The default (varpro then BOBYQA): the result counts a variable-projection value at its cost in
    # images (docs/optimizers.md), the callback the images actually compared: never more.
    calls = []
    r = matfit.fit(sphere_scene, target, no_profile=True, callback=lambda *a: calls.append(a))
    assert r.optimizer["method"] == "varpro+bobyqa"
    assert 0 < calls[-1][0] <= r.evaluations
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)


def test_a_callback_exception_stops_the_fit_and_is_raised(sphere_scene):
    target = matfit.render(sphere_scene, TRUTH)

    def callback(*args):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        matfit.fit(sphere_scene, target, optimizer="ga", no_profile=True, callback=callback)


def test_bad_input_raises_value_error_with_the_clis_message(sphere_scene, tmp_path):
    target = matfit.render(sphere_scene, TRUTH)
    with pytest.raises(ValueError, match=r"fit: unknown option 'modle'; did you mean 'model'\?"):
        matfit.fit(sphere_scene, target, modle="phong")
    bad = dict(sphere_scene, camera=dict(sphere_scene["camera"], fov_y_deg=200))
    with pytest.raises(matfit.MatfitError, match=r"camera.fov_y_deg: expected a value in \(0, 180\)"):
        matfit.load_scene(bad)
    with pytest.raises(matfit.MatfitError, match="unknown model 'phongg'"):
        matfit.fit(sphere_scene, target, model="phongg")
    with pytest.raises(matfit.MatfitError, match="target is 48x30 but the camera is 48x40"):
        matfit.fit(sphere_scene, target[:30])
    with pytest.raises(matfit.MatfitError, match="population"):
        matfit.fit(sphere_scene, target, optimizer="ga", population=1)
    with pytest.raises(matfit.MatfitError, match="unknown format 'blendr'"):
        matfit.export(TRUTH, "blendr", str(tmp_path / "x"))
    with pytest.raises(matfit.MatfitError, match="scene file not found"):
        matfit.load_scene(str(tmp_path / "missing.json"))
    with pytest.raises(matfit.MatfitError):
        matfit.load_material({"model": "phong", "kd": [0.5, 0.5]})


def test_two_fits_in_two_threads_run_at_once(sphere_scene):
    # With the GIL released during a fit, the two fits' callbacks interleave; held, one fit's
    # would all come before the other's.
    target = matfit.render(sphere_scene, TRUTH)
    order, results = [], {}

    def run(name):
        def callback(*args):
            order.append(name)
            time.sleep(0.002)
            return True
        results[name] = matfit.fit(sphere_scene, target, optimizer="ga", generations=30, threads=1, seed=5,
                                   no_profile=True, callback=callback)

    threads = [threading.Thread(target=run, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    switches = sum(1 for x, y in zip(order, order[1:]) if x != y)
    assert switches >= 3, order
    assert results["a"].parameters == results["b"].parameters  # the same fit, whatever ran beside it


def test_keyboard_interrupt_stops_the_fit_cleanly(sphere_scene, tmp_path):
    target = matfit.render(sphere_scene, TRUTH)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        matfit.fit(sphere_scene, target, optimizer="ga", generations=100000, no_profile=True,
                   outdir=str(tmp_path / "out"))
    assert time.monotonic() - t0 < 20
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["stop_reason"] == "interrupted"


def test_several_views_and_a_uint8_target(sphere_scene):
    other = dict(sphere_scene, lights=[{"type": "point", "position": [-3, 1, 3], "intensity": [9, 9, 9]}])
    a = matfit.render(sphere_scene, TRUTH)
    b = matfit.render(other, TRUTH)
    r = matfit.fit(sphere_scene, a, views=[(other, b)], model="phong", no_profile=True)
    assert len(r.views) == 2 and abs(r.parameters["ks"] - 0.4) < 1e-3
    # An 8-bit display-encoded target, as a PNG's.
    srgb = np.where(a <= 0.0031308, 12.92 * a, 1.055 * np.power(np.clip(a, 0.0031308, None), 1 / 2.4) - 0.055)
    png = np.round(np.clip(srgb, 0, 1) * 255).astype(np.uint8)
    r8 = matfit.fit(sphere_scene, png, model="phong", no_profile=True)
    assert abs(r8.parameters["ks"] - 0.4) < 0.02


def test_presets_and_export(tmp_path, sphere_scene):
    names = [p["name"] for p in matfit.presets()]
    assert "marble" in names and len(names) == 12
    out = matfit.export({"model": "plastic", "kd": [0.5, 0.3, 0.2], "alpha": 0.1, "eta": 1.5}, "mitsuba3",
                        str(tmp_path / "mi"), scene=sphere_scene)
    assert out["files"] == ["scene.xml"] and out["warnings"] == []
    assert "roughplastic" in (tmp_path / "mi" / "scene.xml").read_text()
    warned = matfit.export(TRUTH, "pbrt-v4", str(tmp_path / "pbrt"))
    assert any("Phong approximated" in w for w in warned["warnings"])
