// Mitsuba 3 and Mitsuba 0.6 export: their XML scene formats (mitsuba.readthedocs.io, "Scene file
// format" and the plugin reference; Mitsuba 0.6's documentation, chapter 8), with each plugin's
// parameter names as documented (docs/export.md, "Mitsuba 3", "Mitsuba 0.6").
#include <cmath>
#include <sstream>

#include "matfit/export/conversions.h"
#include "matfit/export/writers.h"
#include "matfit/scene/camera.h"

namespace matfit::exporting {

namespace {

// The two versions' spellings of the same things (Mitsuba 3 renamed camelCase to snake_case).
struct Dialect {
    bool v3;
    const char* to_world() const { return v3 ? "to_world" : "toWorld"; }
    const char* fov_axis() const { return v3 ? "fov_axis" : "fovAxis"; }
    const char* near_clip() const { return v3 ? "near_clip" : "nearClip"; }
    const char* far_clip() const { return v3 ? "far_clip" : "farClip"; }
    const char* sample_count() const { return v3 ? "sample_count" : "sampleCount"; }
    const char* pixel_format() const { return v3 ? "pixel_format" : "pixelFormat"; }
    const char* max_depth() const { return v3 ? "max_depth" : "maxDepth"; }
    const char* int_ior() const { return v3 ? "int_ior" : "intIOR"; }
    const char* ext_ior() const { return v3 ? "ext_ior" : "extIOR"; }
    const char* diffuse_reflectance() const { return v3 ? "diffuse_reflectance" : "diffuseReflectance"; }
    const char* specular_reflectance() const { return v3 ? "specular_reflectance" : "specularReflectance"; }
};

std::string attr3(const Vec3& v) {
    return "x=\"" + num(v.x) + "\" y=\"" + num(v.y) + "\" z=\"" + num(v.z) + "\"";
}
std::string list3(double a, double b, double c) { return num(a) + ", " + num(b) + ", " + num(c); }
std::string rgb(const char* name, const Rgb& c) {
    return std::string("<rgb name=\"") + name + "\" value=\"" + list3(c.r, c.g, c.b) + "\"/>";
}
std::string flt(const char* name, double v) { return std::string("<float name=\"") + name + "\" value=\"" + num(v) + "\"/>"; }
std::string str(const char* name, const std::string& v) {
    return std::string("<string name=\"") + name + "\" value=\"" + v + "\"/>";
}

struct MaterialXml {
    std::string text;             // <bsdf id="matfit"> (and what it refers to)
    std::string shape_refs;       // inside each <shape>
    bool volumetric = false;      // needs a volumetric path tracer
};

MaterialXml material_xml(const Material& material, const Dialect& d, double unit_mm,
                         std::vector<std::string>& warnings) {
    const std::string who = d.v3 ? "mitsuba3" : "mitsuba0.6";
    MaterialXml out;
    out.shape_refs = "<ref id=\"matfit\"/>";
    std::ostringstream o;
    std::visit(
        [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<M, PhongMaterial>) {
                if (!d.v3) {
                    // Mitsuba 0.6 has the (modified) Phong model itself.
                    const ModifiedPhong p = phong_as_modified_phong(m);
                    if (m.ks > 0)
                        warnings.push_back(who + ": Phong's highlight gains Mitsuba's cosine to the light "
                                           "(modified Phong; docs/export.md, \"Phong\")");
                    o << "    <bsdf type=\"phong\" id=\"matfit\">\n        " << rgb("diffuseReflectance", p.diffuse_reflectance)
                      << "\n        " << rgb("specularReflectance", p.specular_reflectance) << "\n        "
                      << flt("exponent", p.exponent) << "\n    </bsdf>\n";
                    return;
                }
                const MicrofacetPhong p = phong_as_microfacet(m);
                if (m.ks <= 0) {
                    o << "    <bsdf type=\"diffuse\" id=\"matfit\">\n        " << rgb("reflectance", p.diffuse_albedo)
                      << "\n    </bsdf>\n";
                    return;
                }
                // blendbsdf is (1 - w) A + w B: the sum rho_d diffuse + w glossy as A = rho_d / (1 - w).
                double w = p.glossy_weight;
                if (w >= 0.95) {
                    warnings.push_back(who + ": Phong's glossy weight " + num(w) + " clipped to 0.95 (blend weight)");
                    w = 0.95;
                }
                warnings.push_back(who + ": Phong approximated by a blend of diffuse and a rough mirror (GGX alpha " +
                                   num(p.ggx_alpha) + ", weight " + num(w) + "; docs/export.md, \"Phong\")");
                o << "    <bsdf type=\"blendbsdf\" id=\"matfit\">\n        " << flt("weight", w) << "\n"
                  << "        <bsdf type=\"diffuse\">\n            " << rgb("reflectance", p.diffuse_albedo * (1 / (1 - w)))
                  << "\n        </bsdf>\n"
                  << "        <bsdf type=\"roughconductor\">\n            " << str("material", "none") << "\n            "
                  << str("distribution", "ggx") << "\n            " << flt("alpha", p.ggx_alpha)
                  << "\n        </bsdf>\n    </bsdf>\n";
            } else if constexpr (std::is_same_v<M, PlasticMaterial>) {
                o << "    <bsdf type=\"roughplastic\" id=\"matfit\">\n        " << str("distribution", "ggx") << "\n        "
                  << flt("alpha", m.alpha) << "\n        " << flt(d.int_ior(), m.eta) << "\n        " << flt(d.ext_ior(), 1)
                  << "\n        " << rgb(d.diffuse_reflectance(), m.kd) << "\n        "
                  << rgb(d.specular_reflectance(), Rgb(m.ks)) << "\n        <boolean name=\"nonlinear\" value=\""
                  << (m.nonlinear ? "true" : "false") << "\"/>\n    </bsdf>\n";
                if (!d.v3)
                    warnings.push_back(who + ": roughplastic's rough transmittance comes from Mitsuba 0.6's "
                                       "precomputed tables (matfit computes Mitsuba 3's); differences below 1%");
            } else if constexpr (std::is_same_v<M, DipoleMaterial>) {
                out.volumetric = true;
                const double alpha = highlight_ggx_alpha(m.highlight_angle_deg);
                if (d.v3) {
                    // A dielectric boundary around a homogeneous medium: the radiative transfer the
                    // dipole approximates, path traced.
                    const Mitsuba3Medium med = mitsuba3_medium(m, unit_mm);
                    warnings.push_back(who + ": the dipole becomes a rough dielectric around a homogeneous medium "
                                       "(exact radiative transfer, which the dipole approximates; docs/export.md)");
                    o << "    <bsdf type=\"roughdielectric\" id=\"matfit\">\n        " << str("distribution", "ggx")
                      << "\n        " << flt("alpha", alpha) << "\n        " << flt("int_ior", m.eta) << "\n        "
                      << flt("ext_ior", 1) << "\n    </bsdf>\n"
                      << "    <!-- sigma_t normalised to a largest channel of 1; scale = its largest value per scene unit -->\n"
                      << "    <medium type=\"homogeneous\" id=\"matfit_medium\">\n        " << rgb("albedo", med.albedo)
                      << "\n        " << rgb("sigma_t", med.sigma_t) << "\n        " << flt("scale", med.scale)
                      << "\n        <phase type=\"hg\">\n            " << flt("g", med.g)
                      << "\n        </phase>\n    </medium>\n";
                    out.shape_refs += "<ref name=\"interior\" id=\"matfit_medium\"/>";
                } else {
                    const Medium med = dipole_medium(m, unit_mm);
                    warnings.push_back(who + ": the dipole's single scattering is not in Mitsuba 0.6's dipole; the "
                                       "highlight as a rough dielectric coating reflection (roughplastic, black base)");
                    o << "    <!-- sigma per mm; scale = mm per scene unit (the scene's unit_mm) -->\n"
                      << "    <subsurface type=\"dipole\" id=\"matfit_dipole\">\n        " << rgb("sigmaA", med.sigma_a)
                      << "\n        " << rgb("sigmaS", med.sigma_s) << "\n        " << flt("scale", med.scale)
                      << "\n        " << flt("g", med.g) << "\n        " << flt("intIOR", med.eta) << "\n        "
                      << flt("extIOR", 1) << "\n    </subsurface>\n"
                      << "    <bsdf type=\"roughplastic\" id=\"matfit\">\n        " << str("distribution", "ggx")
                      << "\n        " << flt("alpha", alpha) << "\n        " << flt("intIOR", m.eta) << "\n        "
                      << flt("extIOR", 1) << "\n        " << rgb("diffuseReflectance", Rgb(0))
                      << "\n        " << rgb("specularReflectance", Rgb(m.specular ? 1 : 0)) << "\n    </bsdf>\n";
                    out.shape_refs += "<ref id=\"matfit_dipole\"/>";
                }
            } else {
                static_assert(sizeof(M) == 0, "a new model needs its export mapping (export/, docs/export.md)");
            }
        },
        material);
    out.text = o.str();
    return out;
}

std::string write_mitsuba(const Material& material, const SceneExport& s, const Dialect& d,
                          std::vector<std::string>& warnings) {
    const double unit_mm = s.scene ? s.scene->unit_mm : 1.0;
    const MaterialXml mat = material_xml(material, d, unit_mm, warnings);
    std::ostringstream o;
    o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<!-- matfit export for " << (d.v3 ? "Mitsuba 3" : "Mitsuba 0.6")
      << " (docs/export.md) -->\n<scene version=\"" << (d.v3 ? "3.0.0" : "0.6.0") << "\">\n";
    if (!s.scene) {
        o << "    <!-- The material alone: attach it to a shape with " << mat.shape_refs
          << "; coefficients per mm (scale 1): set the medium's scale to mm per scene unit. -->\n"
          << mat.text << "</scene>\n";
        return o.str();
    }
    const Scene& scene = *s.scene;
    const Camera& c = scene.camera;
    const CameraFrame f = camera_frame(c);
    if (mat.volumetric)
        o << "    <integrator type=\"" << (d.v3 ? "volpath" : "path") << "\">\n        <integer name=\"" << d.max_depth()
          << "\" value=\"-1\"/>\n    </integrator>\n";
    else if (d.v3)
        o << "    <!-- Direct light only, as matfit renders opaque models. -->\n"
          << "    <integrator type=\"path\">\n        <integer name=\"max_depth\" value=\"2\"/>\n    </integrator>\n";
    else
        o << "    <!-- Direct light only, as matfit renders opaque models. -->\n    <integrator type=\"direct\"/>\n";
    const Bounds3 b = scene_bounds(scene);
    const double extent = std::max(length(b.hi - c.eye), length(b.lo - c.eye)) + b.diagonal();
    if (c.type == Camera::Type::perspective) {
        o << "    <sensor type=\"perspective\">\n        " << str(d.fov_axis(), "y") << "\n        "
          << flt("fov", c.fov_y_deg) << "\n";
    } else {
        o << "    <sensor type=\"orthographic\">\n";
    }
    o << "        " << flt(d.near_clip(), extent * 1e-5) << "\n        " << flt(d.far_clip(), extent * 10) << "\n"
      << "        <transform name=\"" << d.to_world() << "\">\n";
    // The orthographic sensor sees [-1, 1] across the width: scaled by half the view's width.
    if (c.type == Camera::Type::orthographic)
        o << "            <scale value=\"" << num(c.view_height * aspect(c) / 2) << "\"/>\n";
    o << "            <lookat origin=\"" << list3(c.eye.x, c.eye.y, c.eye.z) << "\" target=\""
      << list3(c.look_at.x, c.look_at.y, c.look_at.z) << "\" up=\"" << list3(f.up.x, f.up.y, f.up.z) << "\"/>\n"
      << "        </transform>\n"
      << "        <sampler type=\"independent\">\n            <integer name=\"" << d.sample_count() << "\" value=\""
      << s.samples << "\"/>\n        </sampler>\n"
      << "        <film type=\"hdrfilm\">\n            <integer name=\"width\" value=\"" << c.width
      << "\"/>\n            <integer name=\"height\" value=\"" << c.height << "\"/>\n            "
      << str(d.pixel_format(), "rgb") << "\n            <rfilter type=\"box\"/>\n        </film>\n    </sensor>\n";
    const double e = scene.exposure;
    for (const Light& light : scene.lights) {
        if (const auto* p = std::get_if<PointLight>(&light)) {
            o << "    <emitter type=\"point\">\n        <point name=\"position\" " << attr3(p->position) << "/>\n        "
              << rgb("intensity", p->intensity * e) << "\n    </emitter>\n";
        } else {
            const auto& dl = std::get<DirectionalLight>(light);
            o << "    <emitter type=\"directional\">\n        <vector name=\"direction\" " << attr3(normalize(dl.direction))
              << "/>\n        " << rgb("irradiance", dl.irradiance * e) << "\n    </emitter>\n";
        }
    }
    if (s.ambient.r > 0 || s.ambient.g > 0 || s.ambient.b > 0)
        o << "    <emitter type=\"constant\">\n        " << rgb("radiance", s.ambient * e) << "\n    </emitter>\n";
    o << mat.text;
    for (std::size_t i = 0; i < scene.shapes.size(); ++i) {
        if (const auto* sp = std::get_if<Sphere>(&scene.shapes[i])) {
            o << "    <shape type=\"sphere\">\n        <point name=\"center\" " << attr3(sp->center) << "/>\n        "
              << flt("radius", sp->radius) << "\n        " << mat.shape_refs << "\n    </shape>\n";
        } else {
            o << "    <shape type=\"ply\">\n        " << str("filename", s.shape_files[i]) << "\n        "
              << mat.shape_refs << "\n    </shape>\n";
        }
    }
    o << "</scene>\n";
    return o.str();
}

}  // namespace

std::string write_mitsuba3(const Material& m, const SceneExport& s, std::vector<std::string>& warnings) {
    return write_mitsuba(m, s, Dialect{true}, warnings);
}

std::string write_mitsuba06(const Material& m, const SceneExport& s, std::vector<std::string>& warnings) {
    return write_mitsuba(m, s, Dialect{false}, warnings);
}

}  // namespace matfit::exporting
