#!/usr/bin/env python3
"""The exported pbrt-v4 and Mitsuba files (issue 18, item 3): written by `matfit export` for every
model, with and without a scene, then checked for syntax (Mitsuba: well-formed XML, every plugin and
parameter name one of its documentation's; pbrt-v4: the scene format's tokens, directives, typed
parameters, balanced blocks, every parameter one its documentation lists) and for conversions
computed here by hand. The Blender script must compile and carry the hand-computed light powers.
Usage: check_export_files.py MATFIT SCENE (exit 1 with a message on the first failure)."""
import json
import math
import os
import py_compile
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

MATFIT, SCENE = sys.argv[1], sys.argv[2]

# Mitsuba 3 plugin reference (mitsuba.readthedocs.io/en/stable/src/generated/plugins_*.html): the
# parameters of each plugin matfit writes.
MITSUBA3 = {
    ("bsdf", "diffuse"): {"reflectance"},
    ("bsdf", "roughplastic"): {"distribution", "alpha", "int_ior", "ext_ior", "specular_reflectance",
                               "diffuse_reflectance", "nonlinear", "sample_visible"},
    ("bsdf", "roughconductor"): {"material", "eta", "k", "specular_reflectance", "distribution", "alpha",
                                 "alpha_u", "alpha_v", "sample_visible"},
    ("bsdf", "roughdielectric"): {"int_ior", "ext_ior", "specular_reflectance", "specular_transmittance",
                                  "distribution", "alpha", "alpha_u", "alpha_v", "sample_visible"},
    ("bsdf", "blendbsdf"): {"weight"},
    ("medium", "homogeneous"): {"albedo", "sigma_t", "scale", "sample_emitters"},
    ("phase", "hg"): {"g"},
    ("sensor", "perspective"): {"to_world", "fov", "fov_axis", "focal_length", "near_clip", "far_clip"},
    ("sensor", "orthographic"): {"to_world", "near_clip", "far_clip"},
    ("film", "hdrfilm"): {"width", "height", "file_format", "pixel_format", "component_format"},
    ("rfilter", "box"): set(),
    ("sampler", "independent"): {"sample_count", "seed"},
    ("integrator", "path"): {"max_depth", "rr_depth", "hide_emitters"},
    ("integrator", "volpath"): {"max_depth", "rr_depth", "hide_emitters"},
    ("emitter", "point"): {"position", "intensity", "to_world"},
    ("emitter", "directional"): {"direction", "irradiance", "to_world"},
    ("emitter", "constant"): {"radiance"},
    ("shape", "ply"): {"filename", "face_normals", "flip_normals", "to_world", "interior", "exterior"},
    ("shape", "sphere"): {"center", "radius", "flip_normals", "to_world", "interior", "exterior"},
}
# Mitsuba 0.6 documentation (chapter 8, "Plugin reference").
MITSUBA06 = {
    ("bsdf", "phong"): {"exponent", "specularReflectance", "diffuseReflectance"},
    ("bsdf", "diffuse"): {"reflectance"},
    ("bsdf", "roughplastic"): {"distribution", "alpha", "intIOR", "extIOR", "specularReflectance",
                               "diffuseReflectance", "nonlinear"},
    ("subsurface", "dipole"): {"material", "sigmaA", "sigmaS", "sigmaT", "albedo", "scale", "intIOR", "extIOR",
                               "g", "irrSamples"},
    ("sensor", "perspective"): {"toWorld", "fov", "fovAxis", "focalLength", "nearClip", "farClip"},
    ("sensor", "orthographic"): {"toWorld", "nearClip", "farClip"},
    ("film", "hdrfilm"): {"width", "height", "fileFormat", "pixelFormat", "componentFormat"},
    ("rfilter", "box"): set(),
    ("sampler", "independent"): {"sampleCount"},
    ("integrator", "direct"): {"shadingSamples", "emitterSamples", "bsdfSamples", "strictNormals", "hideEmitters"},
    ("integrator", "path"): {"maxDepth", "rrDepth", "strictNormals", "hideEmitters"},
    ("emitter", "point"): {"toWorld", "position", "intensity", "samplingWeight"},
    ("emitter", "directional"): {"toWorld", "direction", "irradiance", "samplingWeight"},
    ("emitter", "constant"): {"radiance", "samplingWeight"},
    ("shape", "ply"): {"filename", "faceNormals", "maxSmoothAngle", "flipNormals", "srgb", "toWorld"},
    ("shape", "sphere"): {"center", "radius", "toWorld", "flipNormals"},
}
VALUE_TAGS = {"float", "integer", "boolean", "string", "rgb", "spectrum", "point", "vector", "transform", "ref"}

# pbrt-v4 file format (pbrt.org/fileformat-v4): directives, parameter types, the parameters of what
# matfit writes.
PBRT_DIRECTIVES = {"Scale", "LookAt", "Camera", "Sampler", "Integrator", "PixelFilter", "Film", "WorldBegin",
                   "LightSource", "MakeNamedMaterial", "NamedMaterial", "Shape", "AttributeBegin", "AttributeEnd",
                   "Translate"}
PBRT_TYPES = {"integer", "float", "point2", "vector2", "point3", "vector3", "normal3", "spectrum", "rgb",
              "blackbody", "bool", "string", "texture"}
PBRT_PARAMS = {
    ("Camera", "perspective"): {"fov", "lensradius", "focaldistance", "frameaspectratio", "screenwindow"},
    ("Camera", "orthographic"): {"lensradius", "focaldistance", "frameaspectratio", "screenwindow"},
    ("Sampler", "zsobol"): {"pixelsamples", "randomization", "seed"},
    ("Integrator", "path"): {"maxdepth", "regularize", "lightsampler"},
    ("Integrator", "volpath"): {"maxdepth", "regularize", "lightsampler"},
    ("PixelFilter", "box"): {"xradius", "yradius"},
    ("Film", "rgb"): {"xresolution", "yresolution", "filename", "iso", "whitebalance", "sensor"},
    ("LightSource", "point"): {"I", "from", "scale", "power"},
    ("LightSource", "distant"): {"L", "from", "to", "scale", "illuminance"},
    ("LightSource", "infinite"): {"L", "filename", "scale", "illuminance"},
    ("Material", "diffuse"): {"reflectance"},
    ("Material", "conductor"): {"eta", "k", "roughness", "uroughness", "vroughness", "remaproughness", "reflectance"},
    ("Material", "coateddiffuse"): {"reflectance", "roughness", "uroughness", "vroughness", "thickness", "eta",
                                    "albedo", "g", "maxdepth", "nsamples", "remaproughness"},
    ("Material", "subsurface"): {"sigma_a", "sigma_s", "scale", "eta", "g", "mfp", "reflectance", "roughness",
                                 "uroughness", "vroughness", "remaproughness", "name"},
    ("Material", "mix"): {"materials", "amount"},
    ("Shape", "plymesh"): {"filename"},
    ("Shape", "sphere"): {"radius", "zmin", "zmax", "phimax"},
}

MATERIALS = {
    "lambertian": {"model": "phong", "kd": [0.15, 0.2, 0.25], "ks": 0, "b_deg": 10},
    "phong": {"model": "phong", "kd": [0.12, 0.09, 0.06], "ks": 0.35, "b_deg": 12},
    "plastic": {"model": "plastic", "kd": [0.5, 0.3, 0.2], "alpha": 0.08, "eta": 1.5, "ks": 1, "nonlinear": True},
    "dipole": {"model": "dipole", "eta": 1.3, "g": 0.25, "sigma_s": [2.0, 2.5, 3.0], "sigma_a": [0.01, 0.02, 0.5],
               "b_deg": 20},
}


def fail(msg):
    print("check_export_files: FAIL: " + msg)
    sys.exit(1)


def export(material, fmt, outdir, scene=True):
    cmd = [MATFIT, "export", json.dumps(material), "--to", fmt, "-o", outdir] + (["--scene", SCENE] if scene else [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(" ".join(cmd) + ": exit %d: %s" % (r.returncode, r.stderr))
    return r


def floats(text):
    return [float(v) for v in text.replace(",", " ").split()]


def check_mitsuba(path, table, version):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        fail("%s: not well-formed XML: %s" % (path, e))
    if root.tag != "scene" or root.get("version") != version:
        fail("%s: root is <%s version=%s>, expected <scene version=%s>" % (path, root.tag, root.get("version"), version))
    ids = {e.get("id") for e in root.iter() if e.get("id") and e.tag not in VALUE_TAGS}
    for e in root.iter():
        if e.tag == "ref" and e.get("id") not in ids:
            fail("%s: <ref id=%s> names nothing" % (path, e.get("id")))
        if e.tag in VALUE_TAGS or e.tag in ("scene", "lookat", "scale"):
            continue
        key = (e.tag, e.get("type"))
        if key not in table:
            fail("%s: plugin <%s type=%s> is not one matfit should write" % (path, *key))
        for child in e:
            name = child.get("name")
            if child.tag in VALUE_TAGS and name is not None and name not in table[key]:
                fail("%s: <%s type=%s> has no parameter '%s' (documented: %s)" % (path, *key, name, sorted(table[key])))
    return root


def tokenize_pbrt(path):
    text = open(path).read()
    tokens = []
    for m in re.finditer(r'#[^\n]*|"[^"\n]*"|\[|\]|[^\s\[\]"#]+|"', text):
        t = m.group(0)
        if t.startswith("#"):
            continue
        if t == '"':
            fail("%s: unterminated string" % path)
        tokens.append(t)
    return tokens


def check_pbrt(path, scene):
    tokens = tokenize_pbrt(path)
    i, depth, world, named, used = 0, 0, False, set(), set()
    statements = []
    while i < len(tokens):
        d = tokens[i]
        if d not in PBRT_DIRECTIVES:
            fail("%s: '%s' is not a pbrt-v4 directive" % (path, d))
        i += 1
        args = []
        while i < len(tokens) and tokens[i] not in PBRT_DIRECTIVES:
            if tokens[i] == "[":
                j = tokens.index("]", i)
                args.append(tokens[i + 1:j])
                i = j + 1
            else:
                args.append(tokens[i])
                i += 1
        statements.append((d, args))
        if d == "AttributeBegin":
            depth += 1
        elif d == "AttributeEnd":
            depth -= 1
            if depth < 0:
                fail("%s: AttributeEnd without AttributeBegin" % path)
        elif d == "WorldBegin":
            if world:
                fail("%s: two WorldBegin" % path)
            world = True
        elif d in ("Shape", "LightSource") and scene and not world:
            fail("%s: %s before WorldBegin" % (path, d))
        if d in ("Camera", "Sampler", "Integrator", "PixelFilter", "Film", "LightSource", "Shape", "MakeNamedMaterial"):
            if not args or not args[0].startswith('"'):
                fail("%s: %s needs a quoted name first" % (path, d))
            rest = args[1:]
            kind = args[0].strip('"')
            params = {}
            while rest:
                decl = rest.pop(0)
                if not (decl.startswith('"') and len(decl.strip('"').split()) == 2):
                    fail('%s: %s: expected "type name", got %s' % (path, d, decl))
                ptype, pname = decl.strip('"').split()
                if ptype not in PBRT_TYPES:
                    fail("%s: %s: unknown parameter type %s" % (path, d, ptype))
                if not rest:
                    fail("%s: %s: parameter %s has no value" % (path, d, pname))
                value = rest.pop(0)
                params[pname] = (ptype, value if isinstance(value, list) else [value])
            if d == "MakeNamedMaterial":
                named.add(kind)
                kind = params.get("type", (None, ['""']))[1][0].strip('"')
                params.pop("type", None)
                table_key = ("Material", kind)
            else:
                table_key = (d, kind)
            if table_key not in PBRT_PARAMS:
                fail("%s: %s \"%s\" is not one matfit should write" % (path, d, kind))
            for p in params:
                if p not in PBRT_PARAMS[table_key]:
                    fail("%s: %s \"%s\" has no parameter '%s'" % (path, d, kind, p))
            if "materials" in params:
                used.update(v.strip('"') for v in params["materials"][1])
            statements[-1] = (d, kind, params)
        if d == "NamedMaterial":
            used.add(args[0].strip('"'))
    if depth != 0:
        fail("%s: unbalanced AttributeBegin/End" % path)
    if not used <= named:
        fail("%s: materials used but not made: %s" % (path, used - named))
    if scene and not world:
        fail("%s: no WorldBegin" % path)
    return statements


def close(a, b, rel=1e-6):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-30)


def main():
    scene_json = json.load(open(SCENE))
    lights = scene_json["lights"]
    with tempfile.TemporaryDirectory(prefix="matfit_export_check_") as work:
        check_all(work, scene_json, lights)


def check_all(work, scene_json, lights):
    for name, material in MATERIALS.items():
        for with_scene in (True, False):
            tag = "%s-%s" % (name, "scene" if with_scene else "material")
            stem = "scene" if with_scene else "material"
            # Mitsuba 3
            out = os.path.join(work, tag + "-mi3")
            export(material, "mitsuba3", out, with_scene)
            root = check_mitsuba(os.path.join(out, stem + ".xml"), MITSUBA3, "3.0.0")
            if name == "dipole":
                med = root.find("medium")
                st = [a + s for a, s in zip(material["sigma_a"], material["sigma_s"])]
                unit = scene_json.get("unit_mm", 1) if with_scene else 1
                scale = float(med.find("float[@name='scale']").get("value"))
                if not close(scale, max(st) * unit):
                    fail("%s: Mitsuba 3 scale %g, by hand %g" % (tag, scale, max(st) * unit))
                sig = floats(med.find("rgb[@name='sigma_t']").get("value"))
                alb = floats(med.find("rgb[@name='albedo']").get("value"))
                for c in range(3):
                    if not (close(sig[c], st[c] / max(st)) and close(alb[c], material["sigma_s"][c] / st[c])):
                        fail("%s: Mitsuba 3 sigma_t/albedo channel %d" % (tag, c))
            if name == "plastic":
                b = root.find("bsdf")
                if b.get("type") != "roughplastic" or b.find("float[@name='int_ior']").get("value") != "1.5" \
                        or b.find("boolean[@name='nonlinear']").get("value") != "true":
                    fail("%s: Mitsuba 3 roughplastic parameters" % tag)
            if with_scene:
                pts = [e for e in root.findall("emitter") if e.get("type") == "point"]
                if len(pts) != sum(1 for l in lights if l["type"] == "point"):
                    fail("%s: Mitsuba 3 point lights" % tag)
                if floats(pts[0].find("rgb").get("value")) != [float(v) for v in lights[0]["intensity"]]:
                    fail("%s: Mitsuba 3 intensity is matfit's W/sr" % tag)
                cam = root.find("sensor")
                if cam.find("string[@name='fov_axis']").get("value") != "y" or \
                        float(cam.find("float[@name='fov']").get("value")) != scene_json["camera"]["fov_y_deg"]:
                    fail("%s: Mitsuba 3 field of view" % tag)
            # Mitsuba 0.6
            out = os.path.join(work, tag + "-mi06")
            export(material, "mitsuba0.6", out, with_scene)
            root = check_mitsuba(os.path.join(out, stem + ".xml"), MITSUBA06, "0.6.0")
            if name == "dipole":
                ss = root.find("subsurface")
                unit = scene_json.get("unit_mm", 1) if with_scene else 1
                if not close(float(ss.find("float[@name='scale']").get("value")), unit) or \
                        floats(ss.find("rgb[@name='sigmaS']").get("value")) != material["sigma_s"]:
                    fail("%s: Mitsuba 0.6 dipole: full sigma_s per mm with scale = unit_mm" % tag)
            if name == "phong":
                b = root.find("bsdf")
                a = -math.log(2) / math.log(math.cos(math.radians(material["b_deg"])))
                if not close(float(b.find("float[@name='exponent']").get("value")), a) or not close(
                        floats(b.find("rgb[@name='specularReflectance']").get("value"))[0],
                        2 * math.pi * material["ks"] / (a + 2)):
                    fail("%s: Mitsuba 0.6 phong exponent and specular reflectance by hand" % tag)
            # pbrt-v4
            out = os.path.join(work, tag + "-pbrt")
            export(material, "pbrt-v4", out, with_scene)
            statements = check_pbrt(os.path.join(out, stem + ".pbrt"), with_scene)
            mats = {s[1]: s[2] for s in statements if len(s) == 3 and s[0] == "MakeNamedMaterial"}
            if name == "dipole":
                sub = mats["subsurface"]
                unit = scene_json.get("unit_mm", 1) if with_scene else 1
                if not close(float(sub["scale"][1][0]), unit) or [float(v) for v in sub["sigma_a"][1]] != material["sigma_a"]:
                    fail("%s: pbrt-v4 subsurface sigma_a per mm with scale = unit_mm" % tag)
            if name == "plastic":
                cd = mats["coateddiffuse"]
                if float(cd["roughness"][1][0]) != 0.08 or cd["remaproughness"][1][0] != "false":
                    fail("%s: pbrt-v4 coateddiffuse roughness is alpha, not remapped" % tag)
            if with_scene:
                fovs = [s[2]["fov"] for s in statements if len(s) == 3 and s[0] == "Camera"]
                w, h = scene_json["camera"]["width"], scene_json["camera"]["height"]
                want = scene_json["camera"]["fov_y_deg"] if w >= h else math.degrees(
                    2 * math.atan(math.tan(math.radians(scene_json["camera"]["fov_y_deg"]) / 2) * w / h))
                if not close(float(fovs[0][1][0]), want):
                    fail("%s: pbrt-v4 fov is the shorter axis's" % tag)
            # Blender
            out = os.path.join(work, tag + "-blender")
            export(material, "blender", out, with_scene)
            script = os.path.join(out, stem + ".py")
            try:
                py_compile.compile(script, doraise=True)
            except py_compile.PyCompileError as e:
                fail("%s: %s" % (script, e))
            data = json.loads(json.loads(re.search(r"^DATA = json\.loads\((.*)\)$", open(script).read(), re.M).group(1)))
            if with_scene:
                for want, got in zip(lights, data["scene"]["lights"]):
                    v = want.get("intensity") or want.get("irradiance")
                    factor = 4 * math.pi if want["type"] == "point" else 1
                    if not close(got["energy"], factor * max(v)) or any(
                            not close(got["color"][c], v[c] / max(v)) for c in range(3)):
                        fail("%s: Blender light energy and colour by hand" % tag)
    print("check_export_files: %d exports checked" % (len(MATERIALS) * 2 * 4))


main()
