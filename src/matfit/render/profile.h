// The radial profile of a BSSRDF's multiple scattering, behind one type. What sums Rd over
// surface points (the Jensen-Buhler hierarchy, irradiance.h; the reference renderer, dipole.h)
// and the fit's binned tables (dipole_cache.cpp) see a RadialProfile and its queries, never a
// particular model:
//   RadialProfile(sigma_s, sigma_a, g, eta)   per colour channel, coefficients per mm
//   rd(r)          Rd at distance r (mm), per mm^2
//   rd_disc(r)     the integral of Rd over the disc of radius r (the near-field cap, the control variate)
//   rd_total()     the integral over the plane: the total diffuse reflectance
//   sigma_tr       the effective extinction, 1/mm (the point spacing follows 1 / sigma_tr)
// Jensen et al. 2001's dipole (bssrdf.h) is the only profile. A better one (d'Eon's better dipole,
// photon beam diffusion) is a struct with the same members, named here.
#pragma once

#include <concepts>

#include "matfit/render/bssrdf.h"

namespace matfit {

template <class P>
concept RadialProfileType = std::constructible_from<P, double, double, double, double> &&
    requires(const P& p, double r) {
    { p.rd(r) } -> std::same_as<double>;
    { p.rd_disc(r) } -> std::same_as<double>;
    { p.rd_total() } -> std::same_as<double>;
    { p.sigma_tr } -> std::convertible_to<double>;
};

using RadialProfile = JensenDipoleProfile;
static_assert(RadialProfileType<RadialProfile>);

}  // namespace matfit
