// Blender export: one Python script for Blender 3.4+ (Cycles) that builds the material as a node
// graph and, with a scene, the camera, lights, meshes and render settings; run headless it renders
// to EXR (docs/export.md, "Blender"). The numbers are conversions.h's; the script holds them as JSON.
#include <cmath>

#include "matfit/core/json_reader.h"
#include "matfit/export/conversions.h"
#include "matfit/export/writers.h"
#include "matfit/scene/camera.h"

namespace matfit::exporting {

namespace {

Json rgb(const Rgb& c) { return Json::array({c.r, c.g, c.b}); }
Json vec(const Vec3& v) { return Json::array({v.x, v.y, v.z}); }

Json material_spec(const Material& material, std::vector<std::string>& warnings) {
    Json j;
    std::visit(
        [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<M, PhongMaterial>) {
                const MicrofacetPhong p = phong_as_microfacet(m);
                j = {{"kind", "phong"}, {"diffuse", rgb(p.diffuse_albedo)}, {"glossy_alpha", p.ggx_alpha},
                     {"glossy_weight", p.glossy_weight}};
                if (m.ks > 0)
                    warnings.push_back("blender: Phong's highlight approximated by a GGX lobe (alpha " +
                                       num(p.ggx_alpha) + ", weight " + num(p.glossy_weight) +
                                       "; docs/export.md, \"Phong\")");
                if (std::max({p.diffuse_albedo.r, p.diffuse_albedo.g, p.diffuse_albedo.b}) > 1)
                    warnings.push_back("blender: the diffuse albedo pi kd exceeds 1 (matfit's Phong has no 1/pi); "
                                       "written as it is");
                if (m.ka && !(m.ka->r == m.kd.r && m.ka->g == m.kd.g && m.ka->b == m.kd.b))
                    warnings.push_back("blender: Phong's ka differs from kd; the world light is reflected with kd");
            } else if constexpr (std::is_same_v<M, PlasticMaterial>) {
                const BlenderCoatedDiffuse c = blender_coated_diffuse(m);
                Json ramp = Json::array();
                for (const auto& [mu, f] : c.view_ramp) ramp.push_back(Json::array({mu, f}));
                j = {{"kind", "plastic"}, {"base", rgb(c.base)}, {"view_ramp", ramp},
                     {"specular", c.specular}, {"roughness", c.roughness}, {"ks", m.ks}};
                warnings.push_back("blender: plastic's coating transmittance towards the light is approximated "
                                   "(Cycles' shader nodes do not see the light direction; scale " +
                                   num(c.light_scale) + "; docs/export.md, \"Plastic\")");
            } else if constexpr (std::is_same_v<M, DipoleMaterial>) {
                const CyclesSubsurface s = cycles_subsurface(m, 1.0);  // radius per mm; scaled below
                j = {{"kind", "dipole"}, {"color", rgb(s.color)}, {"radius_mm", rgb(s.radius)},
                     {"anisotropy", s.anisotropy}, {"ior", s.ior},
                     {"specular", m.specular ? principled_specular(m.eta) : 0.0},
                     {"roughness", std::sqrt(highlight_ggx_alpha(m.highlight_angle_deg))}};
                warnings.push_back("blender: the dipole becomes Cycles' random-walk subsurface scattering "
                                   "(a path-traced medium with the same coefficients, not the diffusion "
                                   "approximation; docs/export.md, \"Dipole\")");
                if (!m.multiple || !m.single)
                    warnings.push_back("blender: the random walk includes every order of scattering; the "
                                       "material's components subset is not expressible");
            } else {
                static_assert(sizeof(M) == 0, "a new model needs its export mapping (export/, docs/export.md)");
            }
        },
        material);
    return j;
}

Json scene_spec(const SceneExport& s) {
    const Scene& scene = *s.scene;
    const Camera& c = scene.camera;
    const CameraFrame f = camera_frame(c);
    Json cam = {{"type", c.type == Camera::Type::perspective ? "perspective" : "orthographic"},
                {"eye", vec(c.eye)},
                {"right", vec(f.right)},
                {"up", vec(f.up)},
                {"forward", vec(f.forward)},
                {"fov_y_deg", c.fov_y_deg},
                {"view_height", c.view_height},
                {"width", c.width},
                {"height", c.height}};
    const Bounds3 b = scene_bounds(scene);
    const double extent = std::max(length(b.hi - c.eye), length(b.lo - c.eye)) + b.diagonal();
    cam["clip_start"] = extent * 1e-5;
    cam["clip_end"] = extent * 10;
    Json lights = Json::array();
    for (const Light& light : scene.lights) {
        if (const auto* p = std::get_if<PointLight>(&light)) {
            const BlenderLight l = blender_point_light(p->intensity);
            lights.push_back({{"type", "point"}, {"position", vec(p->position)}, {"color", rgb(l.color)},
                              {"energy", l.energy * scene.exposure}});
        } else {
            const auto& d = std::get<DirectionalLight>(light);
            const BlenderLight l = blender_sun_light(d.irradiance);
            lights.push_back({{"type", "sun"}, {"direction", vec(normalize(d.direction))},
                              {"color", rgb(l.color)}, {"energy", l.energy * scene.exposure}});
        }
    }
    Json shapes = Json::array();
    for (std::size_t i = 0; i < scene.shapes.size(); ++i) {
        if (const auto* sp = std::get_if<Sphere>(&scene.shapes[i]))
            shapes.push_back({{"type", "sphere"}, {"center", vec(sp->center)}, {"radius", sp->radius}});
        else
            shapes.push_back({{"type", "mesh"}, {"file", s.shape_files[i]}});
    }
    return {{"camera", cam}, {"lights", lights}, {"shapes", shapes}, {"ambient", rgb(s.ambient * scene.exposure)},
            {"exposure", scene.exposure}, {"unit_mm", scene.unit_mm}, {"samples", s.samples}};
}

// The script's fixed part: reads DATA (set above it), builds, and renders when asked.
constexpr const char* kScript = R"PY(
HERE = os.path.dirname(os.path.abspath(__file__))


def _link(tree, a, b):
    tree.links.new(a, b)


def _value(tree, v):
    # A Value node, so that a socket gets a number outside its slider's range (Specular above 1).
    n = tree.nodes.new("ShaderNodeValue")
    n.outputs[0].default_value = v
    return n.outputs[0]


def _scaled(tree, shader, w):
    # w times a closure: Mix Shader with nothing on its first input for the fraction, Add Shader
    # for the whole part.
    whole, frac = int(math.floor(w)), w - math.floor(w)
    out = None
    for _ in range(whole):
        if out is None:
            out = shader
        else:
            add = tree.nodes.new("ShaderNodeAddShader")
            _link(tree, out, add.inputs[0])
            _link(tree, shader, add.inputs[1])
            out = add.outputs[0]
    if frac > 0:
        mix = tree.nodes.new("ShaderNodeMixShader")
        mix.inputs["Fac"].default_value = frac
        _link(tree, shader, mix.inputs[2])
        if out is None:
            out = mix.outputs[0]
        else:
            add = tree.nodes.new("ShaderNodeAddShader")
            _link(tree, out, add.inputs[0])
            _link(tree, mix.outputs[0], add.inputs[1])
            out = add.outputs[0]
    return out


def _principled(tree, base=(0, 0, 0), specular=0.0, roughness=0.0):
    p = tree.nodes.new("ShaderNodeBsdfPrincipled")
    p.distribution = "GGX"
    p.inputs["Base Color"].default_value = (*base, 1)
    p.inputs["Metallic"].default_value = 0
    p.inputs["Specular Tint"].default_value = 0
    p.inputs["Sheen"].default_value = 0
    p.inputs["Clearcoat"].default_value = 0
    p.inputs["Roughness"].default_value = roughness
    _link(tree, _value(tree, specular), p.inputs["Specular"])
    return p


def make_material(spec, name="matfit"):
    """The fitted material as a Cycles node graph (docs/export.md)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    kind = spec["kind"]
    if kind == "phong":
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        d.inputs["Color"].default_value = (*spec["diffuse"], 1)
        d.inputs["Roughness"].default_value = 0
        shader = d.outputs[0]
        if spec["glossy_weight"] > 0:
            g = tree.nodes.new("ShaderNodeBsdfGlossy")
            g.distribution = "GGX"
            g.inputs["Color"].default_value = (1, 1, 1, 1)
            g.inputs["Roughness"].default_value = math.sqrt(spec["glossy_alpha"])
            add = tree.nodes.new("ShaderNodeAddShader")
            _link(tree, shader, add.inputs[0])
            _link(tree, _scaled(tree, g.outputs[0], spec["glossy_weight"]), add.inputs[1])
            shader = add.outputs[0]
    elif kind == "plastic":
        # The base through the coating: base x ramp(cos_view) on a Principled diffuse (roughness 0,
        # no specular); the coating's reflection: a Principled specular lobe (black base), whose
        # Fresnel is the exact dielectric one for the index its Specular input stands for.
        geo = tree.nodes.new("ShaderNodeNewGeometry")
        dot = tree.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        _link(tree, geo.outputs["Normal"], dot.inputs[0])
        _link(tree, geo.outputs["Incoming"], dot.inputs[1])
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.interpolation = "LINEAR"
        stops = spec["view_ramp"]
        elements = ramp.color_ramp.elements
        while len(elements) < len(stops):
            elements.new(0.5)
        for e, (mu, f) in zip(elements, stops):
            e.position = mu
            e.color = (f, f, f, 1)
        _link(tree, dot.outputs["Value"], ramp.inputs["Fac"])
        tint = tree.nodes.new("ShaderNodeMixRGB")
        tint.blend_type = "MULTIPLY"
        tint.inputs["Fac"].default_value = 1
        tint.inputs["Color1"].default_value = (*spec["base"], 1)
        _link(tree, ramp.outputs["Color"], tint.inputs["Color2"])
        diffuse = _principled(tree)
        _link(tree, tint.outputs["Color"], diffuse.inputs["Base Color"])
        coat = _principled(tree, specular=spec["specular"], roughness=spec["roughness"])
        shader = diffuse.outputs[0]
        if spec["ks"] > 0:
            add = tree.nodes.new("ShaderNodeAddShader")
            _link(tree, shader, add.inputs[0])
            _link(tree, _scaled(tree, coat.outputs[0], spec["ks"]), add.inputs[1])
            shader = add.outputs[0]
    elif kind == "dipole":
        unit_mm = DATA.get("scene", {}).get("unit_mm", 1.0)
        p = _principled(tree, base=spec["color"], specular=spec["specular"], roughness=spec["roughness"])
        p.subsurface_method = "RANDOM_WALK_FIXED_RADIUS"
        p.inputs["Subsurface"].default_value = 1
        p.inputs["Subsurface Color"].default_value = (*spec["color"], 1)
        p.inputs["Subsurface Radius"].default_value = [r / unit_mm for r in spec["radius_mm"]]
        p.inputs["Subsurface IOR"].default_value = spec["ior"]
        p.inputs["Subsurface Anisotropy"].default_value = spec["anisotropy"]
        shader = p.outputs[0]
    else:
        raise ValueError("matfit export: unknown material kind " + kind)
    _link(tree, shader, out.inputs["Surface"])
    return mat


def _set_ply_normals(mesh, path):
    # Blender 3.4's PLY importer drops the file's normals and recomputes its own (angle-weighted);
    # matfit's shading normals are in the file (export.h): set them as custom normals, matched by
    # vertex index after checking that the importer kept the vertices in the file's order.
    import struct
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            header += f.readline()
        count = int([l for l in header.split(b"\n") if l.startswith(b"element vertex")][0].split()[2])
        data = f.read(24 * count)
    values = struct.unpack("<%df" % (6 * count), data)
    if len(mesh.vertices) != count:
        print("matfit export: warning: %s: the importer changed the vertex count; Blender's normals kept" % path)
        return
    for i in range(0, count, max(1, count // 16)):
        if (mesh.vertices[i].co - Vector(values[6 * i:6 * i + 3])).length > 1e-5 * (1 + mesh.vertices[i].co.length):
            print("matfit export: warning: %s: the importer reordered the vertices; Blender's normals kept" % path)
            return
    mesh.use_auto_smooth = True
    mesh.normals_split_custom_set_from_vertices([values[6 * i + 3:6 * i + 6] for i in range(count)])


def build_scene(scene, material):
    """Replaces the open file's contents by the exported scene."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    cam = scene["camera"]
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.render.resolution_x, sc.render.resolution_y = cam["width"], cam["height"]
    sc.render.resolution_percentage = 100
    sc.render.pixel_aspect_x = sc.render.pixel_aspect_y = 1
    sc.cycles.samples = scene["samples"]
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.seed = 0
    # matfit's pixel: the average over its square (box filter one pixel wide).
    sc.cycles.pixel_filter_type = "BOX"
    sc.cycles.filter_width = 1.0
    sc.cycles.sample_clamp_direct = 0
    sc.cycles.sample_clamp_indirect = 0
    sc.cycles.light_sampling_threshold = 0
    # Opaque models: direct light only, as matfit renders them; subsurface needs its bounces.
    if material["kind"] == "dipole":
        sc.cycles.max_bounces = 16
    else:
        sc.cycles.max_bounces = 0
    sc.view_settings.view_transform = "Standard"
    sc.view_settings.look = "None"
    sc.render.film_transparent = False

    world = bpy.data.worlds.new("matfit")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*scene["ambient"], 1)
    bg.inputs["Strength"].default_value = 1
    sc.world = world

    cd = bpy.data.cameras.new("camera")
    cd.sensor_fit = "VERTICAL"
    if cam["type"] == "perspective":
        cd.type = "PERSP"
        cd.angle_y = math.radians(cam["fov_y_deg"])
    else:
        cd.type = "ORTHO"
        cd.ortho_scale = cam["view_height"]
    cd.clip_start, cd.clip_end = cam["clip_start"], cam["clip_end"]
    co = bpy.data.objects.new("camera", cd)
    r, u, f, e = cam["right"], cam["up"], cam["forward"], cam["eye"]
    # Blender's camera looks along its -Z with +Y up: columns right, up, -forward.
    co.matrix_world = Matrix(((r[0], u[0], -f[0], e[0]), (r[1], u[1], -f[1], e[1]),
                              (r[2], u[2], -f[2], e[2]), (0, 0, 0, 1)))
    sc.collection.objects.link(co)
    sc.camera = co

    for i, light in enumerate(scene["lights"]):
        if light["type"] == "point":
            ld = bpy.data.lights.new("light_%d" % i, "POINT")
            ld.shadow_soft_size = 0
        else:
            ld = bpy.data.lights.new("light_%d" % i, "SUN")
            ld.angle = 0
        ld.color = light["color"]
        ld.energy = light["energy"]
        lo = bpy.data.objects.new("light_%d" % i, ld)
        if light["type"] == "point":
            lo.location = light["position"]
        else:
            # A sun shines along its local -Z.
            lo.rotation_mode = "QUATERNION"
            lo.rotation_quaternion = Vector(light["direction"]).to_track_quat("-Z", "Y")
        sc.collection.objects.link(lo)

    mat = make_material(material)
    for i, shape in enumerate(scene["shapes"]):
        if shape["type"] == "sphere":
            bpy.ops.mesh.primitive_uv_sphere_add(segments=256, ring_count=128, radius=shape["radius"],
                                                 location=shape["center"])
            obj = bpy.context.active_object
        else:
            path = os.path.join(HERE, shape["file"])
            bpy.ops.import_mesh.ply(filepath=path)
            obj = bpy.context.selected_objects[0]
        for poly in obj.data.polygons:
            poly.use_smooth = True
        if shape["type"] == "mesh":
            # After the smooth flags: custom normals are stored relative to the normals they imply.
            _set_ply_normals(obj.data, path)
        obj.name = "shape_%d" % i
        # matfit's shadow rays start on the surface itself: no terminator offsets.
        obj.cycles.shadow_terminator_geometry_offset = 0
        obj.cycles.shadow_terminator_offset = 0
        obj.data.materials.clear()
        obj.data.materials.append(mat)
    return sc


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(prog="blender -b --python scene.py --",
                                 description="matfit export: build (and render) the exported scene")
    ap.add_argument("--render", help="render to this EXR (linear)")
    ap.add_argument("--save", help="save the .blend here")
    ap.add_argument("--samples", type=int, help="samples per pixel (default: the export's)")
    ap.add_argument("--threads", type=int, default=0, help="render threads (0: all)")
    args = ap.parse_args(argv)
    if "scene" not in DATA:
        mat = make_material(DATA["material"])
        for obj in bpy.context.selected_objects:
            if obj.type == "MESH":
                obj.data.materials.clear()
                obj.data.materials.append(mat)
        if args.render:
            raise SystemExit("matfit export: material.py has no scene to render (export with --scene)")
    else:
        sc = build_scene(DATA["scene"], DATA["material"])
        if args.samples:
            sc.cycles.samples = args.samples
        if args.threads:
            sc.render.threads_mode = "FIXED"
            sc.render.threads = args.threads
        if args.render:
            s = sc.render.image_settings
            s.file_format = "OPEN_EXR"
            s.color_depth = "32"
            s.color_mode = "RGB"
            s.exr_codec = "ZIP"
            sc.render.filepath = os.path.abspath(args.render)
            sc.render.use_file_extension = False
            bpy.ops.render.render(write_still=True)
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
)PY";

}  // namespace

std::string write_blender(const Material& m, const SceneExport& s, std::vector<std::string>& warnings) {
    Json data;
    data["material"] = material_spec(m, warnings);
    if (s.scene) data["scene"] = scene_spec(s);
    std::string out =
        "# matfit export for Blender 3.4+ (Cycles): docs/export.md.\n"
        "#   blender -b --python-exit-code 1 --python THIS_FILE -- --render out.exr [--samples N] [--save f.blend]\n"
        "# Without a scene (material.py): run in an open file to add the material `matfit` and assign it to\n"
        "# the selected meshes; make_material(DATA[\"material\"]) from your own scripts.\n"
        "import json\nimport math\nimport os\nimport sys\n\nimport bpy\nfrom mathutils import Matrix, Vector\n\n";
    out += "DATA = json.loads(" + Json(data.dump(1)).dump() + ")\n";
    out += kScript;
    return out;
}

}  // namespace matfit::exporting
