// pbrt-v4 export: the scene description format of pbrt-v4 (pbrt.org/fileformat-v4), the material
// as a named material (docs/export.md, "pbrt-v4").
#include <cmath>
#include <sstream>

#include "matfit/export/conversions.h"
#include "matfit/export/writers.h"
#include "matfit/scene/camera.h"

namespace matfit::exporting {

namespace {

std::string triple(double a, double b, double c) { return "[ " + num(a) + " " + num(b) + " " + num(c) + " ]"; }
std::string rgb(const Rgb& c) { return triple(c.r, c.g, c.b); }
std::string point(const Vec3& v) { return triple(v.x, v.y, v.z); }

// MakeNamedMaterial "matfit" (and the materials it mixes). Returns whether it is a BSSRDF (needs
// the volpath integrator).
bool write_material(std::ostream& o, const Material& material, std::vector<std::string>& warnings) {
    bool subsurface = false;
    std::visit(
        [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<M, PhongMaterial>) {
                const MicrofacetPhong p = phong_as_microfacet(m);
                if (m.ks <= 0) {
                    o << "MakeNamedMaterial \"matfit\"\n    \"string type\" [ \"diffuse\" ]\n    \"rgb reflectance\" "
                      << rgb(p.diffuse_albedo) << "\n";
                    return;
                }
                // pbrt-v4's "mix" picks one of two materials with probability `amount`: the sum
                // rho_d diffuse + w glossy is (1 - w) (rho_d / (1 - w)) + w glossy.
                double w = p.glossy_weight;
                if (w >= 0.95) {
                    warnings.push_back("pbrt-v4: Phong's glossy weight " + num(w) + " clipped to 0.95 (mix amount)");
                    w = 0.95;
                }
                warnings.push_back("pbrt-v4: Phong approximated by a mix of diffuse and a rough mirror (GGX alpha " +
                                   num(p.ggx_alpha) + ", weight " + num(w) + "; docs/export.md, \"Phong\")");
                o << "MakeNamedMaterial \"matfit_diffuse\"\n    \"string type\" [ \"diffuse\" ]\n"
                  << "    \"rgb reflectance\" " << rgb(p.diffuse_albedo * (1 / (1 - w))) << "\n";
                o << "# A mirror with Fresnel 1 (eta 1, k large), GGX alpha as in matfit's export mapping.\n"
                  << "MakeNamedMaterial \"matfit_glossy\"\n    \"string type\" [ \"conductor\" ]\n"
                  << "    \"rgb eta\" [ 1 1 1 ]\n    \"rgb k\" [ 1000 1000 1000 ]\n"
                  << "    \"float roughness\" [ " << num(p.ggx_alpha) << " ]\n    \"bool remaproughness\" false\n";
                o << "MakeNamedMaterial \"matfit\"\n    \"string type\" [ \"mix\" ]\n"
                  << "    \"string materials\" [ \"matfit_diffuse\" \"matfit_glossy\" ]\n"
                  << "    \"float amount\" [ " << num(w) << " ]\n";
            } else if constexpr (std::is_same_v<M, PlasticMaterial>) {
                warnings.push_back("pbrt-v4: plastic as coateddiffuse, a stochastic layered BSDF (every internal "
                                   "bounce tinted by kd, as Mitsuba's nonlinear; docs/export.md, \"Plastic\")");
                if (m.ks != 1) warnings.push_back("pbrt-v4: coateddiffuse has no specular weight; ks " + num(m.ks) + " dropped");
                o << "MakeNamedMaterial \"matfit\"\n    \"string type\" [ \"coateddiffuse\" ]\n"
                  << "    \"rgb reflectance\" " << rgb(m.kd) << "\n"
                  << "    \"float roughness\" [ " << num(m.alpha) << " ]\n    \"bool remaproughness\" false\n"
                  << "    \"float eta\" [ " << num(m.eta) << " ]\n    \"float thickness\" [ 0.0001 ]\n"
                  << "    \"integer maxdepth\" [ 64 ]\n    \"integer nsamples\" [ 4 ]\n";
            } else if constexpr (std::is_same_v<M, DipoleMaterial>) {
                subsurface = true;
                const Medium med = dipole_medium(m, 1.0);
                warnings.push_back("pbrt-v4: the dipole becomes pbrt-v4's subsurface material (photon beam "
                                   "diffusion, tabulated; the highlight a GGX dielectric boundary)");
                o << "# sigma per mm; \"scale\" = mm per scene unit (the scene's unit_mm): per scene unit.\n"
                  << "MakeNamedMaterial \"matfit\"\n    \"string type\" [ \"subsurface\" ]\n"
                  << "    \"rgb sigma_a\" " << rgb(med.sigma_a) << "\n    \"rgb sigma_s\" " << rgb(med.sigma_s) << "\n"
                  << "    \"float scale\" [ SCALE ]\n    \"float eta\" [ " << num(med.eta) << " ]\n"
                  << "    \"float g\" [ " << num(med.g) << " ]\n"
                  << "    \"float roughness\" [ " << num(highlight_ggx_alpha(m.highlight_angle_deg)) << " ]\n"
                  << "    \"bool remaproughness\" false\n";
            } else {
                static_assert(sizeof(M) == 0, "a new model needs its export mapping (export/, docs/export.md)");
            }
        },
        material);
    return subsurface;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
        s.replace(at, from.size(), to);
}

}  // namespace

std::string write_pbrt_v4(const Material& material, const SceneExport& s, std::vector<std::string>& warnings) {
    std::ostringstream mat;
    const bool subsurface = write_material(mat, material, warnings);
    std::string material_text = mat.str();
    replace_all(material_text, "SCALE", num(s.scene ? s.scene->unit_mm : 1.0));

    std::ostringstream o;
    o << "# matfit export for pbrt-v4 (docs/export.md)\n";
    if (!s.scene) {
        o << "# The material alone: Import or Include it after WorldBegin, then NamedMaterial \"matfit\".\n"
          << "# Subsurface coefficients: \"scale\" is 1 here (per mm); set it to the millimetres per scene unit.\n"
          << material_text;
        return o.str();
    }
    const Scene& scene = *s.scene;
    const Camera& c = scene.camera;
    const CameraFrame f = camera_frame(c);
    // pbrt's camera space is left-handed: without the mirror the image would be flipped left-right.
    o << "Scale -1 1 1\n"
      << "LookAt " << num(c.eye.x) << " " << num(c.eye.y) << " " << num(c.eye.z) << "  " << num(c.look_at.x) << " "
      << num(c.look_at.y) << " " << num(c.look_at.z) << "  " << num(f.up.x) << " " << num(f.up.y) << " "
      << num(f.up.z) << "\n";
    if (c.type == Camera::Type::perspective) {
        o << "Camera \"perspective\" \"float fov\" [ " << num(shorter_axis_fov_deg(c)) << " ]\n";
    } else {
        const double h = c.view_height / 2, w = h * aspect(c);
        o << "Camera \"orthographic\" \"float screenwindow\" [ " << num(-w) << " " << num(w) << " " << num(-h) << " "
          << num(h) << " ]\n";
    }
    o << "Sampler \"zsobol\" \"integer pixelsamples\" [ " << s.samples << " ]\n"
      << (subsurface ? "Integrator \"volpath\" \"integer maxdepth\" [ 64 ]\n"
                     : "# Direct light only, as matfit renders opaque models.\nIntegrator \"path\" \"integer maxdepth\" [ 1 ]\n")
      << "PixelFilter \"box\" \"float xradius\" [ 0.5 ] \"float yradius\" [ 0.5 ]\n"
      << "Film \"rgb\" \"integer xresolution\" [ " << c.width << " ] \"integer yresolution\" [ " << c.height
      << " ]\n    \"string filename\" [ \"render.exr\" ]\n"
      << "WorldBegin\n";
    const double e = scene.exposure;
    for (const Light& light : scene.lights) {
        if (const auto* p = std::get_if<PointLight>(&light)) {
            o << "LightSource \"point\" \"point3 from\" " << point(p->position) << " \"rgb I\" " << rgb(p->intensity * e)
              << "\n";
        } else {
            const auto& d = std::get<DirectionalLight>(light);
            o << "LightSource \"distant\" \"point3 from\" [ 0 0 0 ] \"point3 to\" " << point(normalize(d.direction))
              << " \"rgb L\" " << rgb(d.irradiance * e) << "\n";
        }
    }
    if (s.ambient.r > 0 || s.ambient.g > 0 || s.ambient.b > 0)
        o << "LightSource \"infinite\" \"rgb L\" " << rgb(s.ambient * e) << "\n";
    o << material_text << "NamedMaterial \"matfit\"\n";
    for (std::size_t i = 0; i < scene.shapes.size(); ++i) {
        if (const auto* sp = std::get_if<Sphere>(&scene.shapes[i])) {
            o << "AttributeBegin\n    Translate " << num(sp->center.x) << " " << num(sp->center.y) << " "
              << num(sp->center.z) << "\n    Shape \"sphere\" \"float radius\" [ " << num(sp->radius)
              << " ]\nAttributeEnd\n";
        } else {
            o << "Shape \"plymesh\" \"string filename\" [ \"" << s.shape_files[i] << "\" ]\n";
        }
    }
    return o.str();
}

}  // namespace matfit::exporting
