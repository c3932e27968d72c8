#include "matfit/render/dipole.h"

#include <algorithm>

#include "matfit/render/ambient.h"
#include "matfit/render/lighting.h"

namespace matfit {

double dipole_spacing(const DipoleMaterial& m, double unit_mm, const DipoleOptions& o) {
    if (o.spacing_mm > 0) return o.spacing_mm / unit_mm;
    double sigma_tr = 0;
    for (int c = 0; c < 3; ++c)
        sigma_tr = std::max(sigma_tr, RadialProfile(m.sigma_s[c], m.sigma_a[c], m.g, m.eta).sigma_tr);
    const double mm = sigma_tr > 0 ? std::min(o.max_spacing_mm, 0.5 / sigma_tr) : o.max_spacing_mm;
    return mm / unit_mm;
}

DipoleRenderer::DipoleRenderer(const Scene& scene, const RayScene& rays, double spacing, const DipoleOptions& options,
                               int ambient_rays)
    : m_scene(&scene),
      m_rays(&rays),
      m_options(options),
      m_points(sample_irradiance_points(scene, rays, spacing, options.max_points,
                                        scene.ambient.is_black() ? 0 : ambient_rays)),
      m_tree(std::make_unique<IrradianceOctree>(m_points)),
      m_ambient_rays(scene.ambient.is_black() ? 0 : ambient_rays) {}

void DipoleRenderer::set_material(const DipoleMaterial& m) {
    m_material = m;
    for (int c = 0; c < 3; ++c) m_channel[c] = RadialProfile(m.sigma_s[c], m.sigma_a[c], m.g, m.eta);
    const double spacing_mm = m_points.spacing * m_scene->unit_mm;
    for (int c = 0; c < 3; ++c) m_rd_cap[c] = near_field_rd_cap(m_channel[c], spacing_mm);
    m_alpha = phong_exponent(m.highlight_angle_deg);
    if (m.multiple) m_tree->set_irradiance(point_irradiance(m_points, m.eta, m.diffuse_entry,
                                                                m_ambient_rays > 0 ? m_scene->ambient : Rgb()));
}

Rgb DipoleRenderer::shade(const SurfaceHit& hit, const Vec3& to_eye) const {
    const DipoleMaterial& m = m_material;
    Rgb out;
    Rgb e_here;  // irradiance at x_o, entry-transmission weighted like the points'
    for (const Light& light : m_scene->lights) {
        const Incidence inc = incidence(light, hit.position);
        const double n_dot_l = dot(hit.normal, inc.to_light);
        if (n_dot_l <= 0 || !visible(*m_rays, hit, inc)) continue;
        e_here += inc.intensity * (n_dot_l * (m.diffuse_entry ? 1.0 : fresnel_ft(m.eta, n_dot_l)));
        if (m.specular) {
            const double r_dot_v = dot(reflect(inc.to_light, hit.normal), to_eye);
            if (r_dot_v > 0) out += inc.intensity * (fresnel_fr(m.eta, n_dot_l) * std::pow(r_dot_v, m_alpha));
        }
    }
    if (m.multiple && m_ambient_rays > 0) {
        const AmbientGeometry g = ambient_geometry(*m_scene, *m_rays, hit, to_eye, m_ambient_rays);
        std::array<float, kAmbientBins> bins;
        for (int b = 0; b < kAmbientBins; ++b) bins[b] = static_cast<float>(g.cosine[b]);
        e_here += m_scene->ambient * ambient_transmitted(bins, m.eta, m.diffuse_entry);
    }
    if (m.multiple) {
        // Control variate: sum Rd E dA = E(x_o) int_plane Rd dA + sum Rd (E_i - E(x_o)) dA. The
        // constant part is integrated in closed form (the total diffuse reflectance), so the
        // discrete sum only carries the variation of E, which vanishes where Rd peaks.
        const IrradianceOctree::Sums s =
            m_tree->sum(hit.position, m_channel, m_rd_cap, m_scene->unit_mm, m_options.max_solid_angle);
        Rgb sum;
        for (int c = 0; c < 3; ++c)
            sum[c] = std::max(0.0, e_here[c] * (m_channel[c].rd_total() - s.area[c]) + s.irradiance[c]);
        const double cos_o = std::max(0.0, dot(hit.normal, to_eye));
        double scale = fresnel_ft(m.eta, cos_o) / kPi;
        if (m.diffuse_entry) scale *= 1.0 - diffuse_fresnel_reflectance(m.eta);
        out += sum * scale;
    }
    if (m.single) out += single_scattering(*m_scene, *m_rays, hit, to_eye, m, m_options.single);
    return out;
}

}  // namespace matfit
