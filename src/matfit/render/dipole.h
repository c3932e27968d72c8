// Rendering the translucent model (paper eq. 3-6): dipole multiple scattering over irradiance
// sample points with the Jensen-Buhler hierarchy, single scattering (single_scatter.h), plus the
// Fresnel-weighted highlight.
//   L_d = (1/pi) Ft(eta, cos theta_o) sum_i Rd(|x_o - x_i|) E_i dA_i
//   L_s = sum_lights v Fr(eta, N.L) I_l max(0, R.V)^alpha
// Ambient light La (the scene's) enters E_i and E(x_o) as La int V Ft cos dw (render/ambient.h);
// the highlight and single scattering see the lights only.
// The sum uses E(x_o) as a control variate: the constant part E(x_o) is integrated over the
// tangent plane in closed form (Jensen 2001 eq. 15), the points carry only E_i - E(x_o), so the
// sum stays accurate where Rd peaks within a spacing of x_o (1/sigma'_t far below the spacing).
#pragma once

#include <memory>

#include "matfit/render/irradiance.h"
#include "matfit/render/material.h"
#include "matfit/render/single_scatter.h"

namespace matfit {

struct DipoleOptions {
    double max_solid_angle = 0.02;  // steradians: use a node's aggregate below this (0: brute force)
    double max_spacing_mm = 1.0;    // irradiance point spacing never exceeds this
    double spacing_mm = 0;          // > 0: exactly this spacing (tests; a fit uses max_spacing_mm)
    std::size_t max_points = 4'000'000;
    SingleScatterOptions single;  // the reference estimator of single scattering
};

// Spacing for a material: half the diffusion length 1 / sigma_tr of its most opaque channel,
// at most max_spacing_mm; returned in scene units.
double dipole_spacing(const DipoleMaterial& m, double unit_mm, const DipoleOptions& o);

// Near-field quadrature: a point stands for about spacing^2 of surface, so its kernel value is
// capped at the mean of Rd over a disc of that area centred on x_o (closed form, rd_disc). Where
// 1/sigma'_t is far below the spacing, Rd(r_i) dA_i of the nearest point would otherwise exceed
// the whole integral and turn small variations of E into dark or bright pixels. Per mm^2.
inline double near_field_rd_cap(const RadialProfile& ch, double spacing_mm) {
    return ch.rd_disc(spacing_mm / std::sqrt(kPi)) / (spacing_mm * spacing_mm);
}

class DipoleRenderer {
public:
    // ambient_rays: occlusion rays per point for the scene's ambient light (none: the scene has none).
    DipoleRenderer(const Scene& scene, const RayScene& rays, double spacing, const DipoleOptions& options,
                   int ambient_rays = 32);

    // Prepares the per-material state (point irradiance, node aggregates, channel constants).
    void set_material(const DipoleMaterial& m);
    Rgb shade(const SurfaceHit& hit, const Vec3& to_eye) const;

    const IrradiancePoints& points() const { return m_points; }

private:
    const Scene* m_scene;
    const RayScene* m_rays;
    DipoleOptions m_options;
    IrradiancePoints m_points;
    std::unique_ptr<IrradianceOctree> m_tree;
    DipoleMaterial m_material;
    RadialProfile m_channel[3]{{1, 1, 0, 1.3}, {1, 1, 0, 1.3}, {1, 1, 0, 1.3}};
    Rgb m_rd_cap;  // per channel, per mm^2
    double m_alpha = 1;
    int m_ambient_rays = 0;
};

}  // namespace matfit
