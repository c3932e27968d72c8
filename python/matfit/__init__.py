"""matfit from Python: render, fit and export with numpy images (docs/python.md).

    import matfit
    scene = matfit.load_scene("scenes/bunny/scene.json")
    truth = {"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15}
    target = matfit.render(scene, truth)                 # float32, height x width x 3, linear
    result = matfit.fit(scene, target, model="phong")    # the CLI's options as keywords
    result.material, result.parameters, result.final_error, result.to_dict()

The same library calls as the `matfit` command line; errors are matfit.MatfitError (a ValueError)
with the command line's one-line message. The GIL is released while matfit works.
"""
import json
import os

import numpy as np

from . import _matfit
from ._matfit import MatfitError, Material, Scene

__all__ = ["MatfitError", "Scene", "Material", "FitResult", "load_scene", "load_material", "render", "fit",
           "presets", "export", "formats"]


def load_scene(scene, base_dir=None):
    """A Scene from a path to a scene file, a dict in the scene file's schema (docs/scene-format.md;
    mesh paths relative to `base_dir`, default the working folder) or a Scene."""
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, dict):
        return _matfit.parse_scene(json.dumps(scene), "<dict>", base_dir or os.getcwd())
    if isinstance(scene, (str, os.PathLike)):
        return _matfit.load_scene(os.fspath(scene))
    raise MatfitError("scene: expected a path, a dict or a matfit.Scene, got %s" % type(scene).__name__)


def load_material(material):
    """A Material from a path to a material file, a dict in its schema (`{"preset": "marble"}`
    included), JSON text, or a Material."""
    if isinstance(material, Material):
        return material
    if isinstance(material, dict):
        return _matfit.load_material(json.dumps(material))
    if isinstance(material, (str, os.PathLike)):
        return _matfit.load_material(os.fspath(material))
    raise MatfitError("material: expected a path, a dict or a matfit.Material, got %s" % type(material).__name__)


def _material_dict(material):
    return json.loads(material.to_json())


def render(scene, material, spp=1, threads=0, ambient=None):
    """The reference renderer's image: float32 numpy array (height, width, 3) of linear radiance
    times the scene's exposure. `ambient` (R, G, B) replaces the scene's ambient radiance."""
    return _matfit.render(load_scene(scene), load_material(material), spp, threads,
                          None if ambient is None else [float(v) for v in ambient])


def _target(target, scene, encoding, name):
    if isinstance(target, (str, os.PathLike)):
        return _matfit.load_target(os.fspath(target), scene, encoding or "")
    array = np.asarray(target)
    if array.dtype == np.uint8 or array.dtype == np.uint16:
        # Integer images as a PNG's: full scale is 1, display-encoded unless encoding="linear".
        values = array.astype(np.float32) / np.iinfo(array.dtype).max
        return _matfit.target_from_array(values, scene, encoding or "", True, name)
    # Floating-point arrays: linear radiance (as an EXR), unless encoding="srgb" says they hold
    # display-encoded values in [0, 1] (as a PNG's).
    if encoding not in (None, "", "linear", "srgb"):
        raise MatfitError("target_encoding: '%s': expected 'srgb' or 'linear'" % encoding)
    return _matfit.target_from_array(array.astype(np.float32), scene, "", encoding == "srgb", name)


def _mask(mask, scene):
    if mask is None:
        return None
    if isinstance(mask, (str, os.PathLike)):
        return _matfit.read_mask(os.fspath(mask), scene)
    return _matfit.mask_from_array(np.asarray(mask, dtype=np.float32), scene)


class FitResult:
    """What a fit found (result.json as attributes): material (dict), parameters (dict name ->
    value), final_error, evaluations, seconds, setup_seconds, stop_reason, uncertainty (noise
    only), intervals (profile likelihood; None with profile=False), views, percent_error (with a
    truth); to_dict() is the whole of result.json."""

    def __init__(self, result, material):
        self._result = result
        self.material = material
        self.parameters = dict(result["parameters"])
        self.final_error = result["final_error"]
        self.evaluations = result["evaluations"]
        self.seconds = result["seconds"]
        self.setup_seconds = result["setup_seconds"]
        self.stop_reason = result["stop_reason"]
        self.optimizer = result.get("optimizer")
        self.uncertainty = result.get("uncertainty")
        # Per parameter {"low", "high"} ("unbounded" on a side where the profile does not rise);
        # the threshold, cost and the names of the wide ones are in to_dict()["interval"].
        self.intervals = result["interval"]["parameters"] if "interval" in result else None
        self.views = result.get("views")
        self.percent_error = result.get("percent_error")
        self.truth = result.get("truth")

    def to_dict(self):
        return json.loads(json.dumps(self._result))

    def __repr__(self):
        return "<matfit.FitResult %s error %.3e, %d evaluations, %.2f s>" % (
            self.material.get("model"), self.final_error, self.evaluations, self.seconds)


def fit(scene=None, target=None, *, views=None, target_encoding=None, mask=None, keep_clipped=None, truth=None,
        callback=None, **options):
    """Fits a material to a target (a path, or a numpy array: float = linear radiance as an EXR,
    uint8/uint16 = a PNG's display-encoded values; target_encoding="srgb" for float arrays of
    display values, "linear" for integer arrays of raw values) seen in `scene`, plus `views`: a
    list of (scene, target) or dicts {"scene", "target", "target_encoding", "mask", "keep_clipped"}.
    Every other keyword is the CLI's flag with underscores: model, optimizer, max_evaluations, fix
    (list of "NAME=VALUE" or a dict), fit_exposure, fit_ambient, spp, threads, seed, population,
    generations, profile / no_profile, model_error, outdir, force, components, ... (docs/cli.md).
    `callback(evaluations, best_error, best_parameters, elapsed_seconds)` is called after each GA
    generation and each evaluation of the other methods; returning False stops the fit with the
    best so far. Ctrl-C (KeyboardInterrupt) stops it cleanly and is raised again."""
    items = []
    if scene is not None or target is not None:
        if scene is None or target is None:
            raise MatfitError("fit: give both scene and target (or views=[...])")
        items.append({"scene": scene, "target": target, "target_encoding": target_encoding, "mask": mask,
                      "keep_clipped": keep_clipped})
    for v in views or []:
        if isinstance(v, dict):
            unknown = set(v) - {"scene", "target", "target_encoding", "mask", "keep_clipped"}
            if unknown:
                raise MatfitError("views: unknown key '%s'" % sorted(unknown)[0])
            items.append(dict({"target_encoding": target_encoding, "mask": None, "keep_clipped": None}, **v))
        else:
            s, t = v
            items.append({"scene": s, "target": t, "target_encoding": target_encoding, "mask": None,
                          "keep_clipped": None})
    native = []
    for i, v in enumerate(items):
        s = load_scene(v["scene"])
        t = _target(v["target"], s, v["target_encoding"], "target" if i == 0 else "view %d target" % (i + 1))
        native.append((s, t, _mask(v["mask"], s), v["keep_clipped"]))
    fix = options.get("fix")
    if isinstance(fix, dict):
        options["fix"] = ["%s=%r" % (k, float(val)) for k, val in fix.items()]
    elif isinstance(fix, str):
        options["fix"] = [fix]
    result_json, material = _matfit.fit(native, options, None if truth is None else load_material(truth), callback)
    return FitResult(json.loads(result_json), _material_dict(material))


def presets():
    """The measured translucent media of Jensen et al. 2001 (name, sigma_s_prime, sigma_a per mm):
    usable as {"preset": name}."""
    return _matfit.presets()


def formats():
    """The export formats."""
    return ["blender", "pbrt-v4", "mitsuba3", "mitsuba0.6"]


def export(material, to, outdir, scene=None, samples=256, force=False):
    """Writes the material (and with `scene` the whole scene) for another renderer, as `matfit
    export` does (docs/export.md); returns {"files": [...], "warnings": [...]}."""
    return _matfit.export_material(load_material(material), to, os.fspath(outdir),
                                   None if scene is None else load_scene(scene), samples, force)
