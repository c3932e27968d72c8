#include "matfit/render/irradiance.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/parallel.h"
#include "matfit/render/lighting.h"

namespace matfit {
namespace {

constexpr double kR2a = 0.7548776662466927, kR2b = 0.5698402909980532;

double frac(double x) { return x - std::floor(x); }

double triangle_area(const TriangleMesh& m, std::size_t t) {
    const Vec3 &a = m.positions[m.indices[3 * t]], &b = m.positions[m.indices[3 * t + 1]],
               &c = m.positions[m.indices[3 * t + 2]];
    return 0.5 * length(cross(b - a, c - a));
}

void add_mesh_points(const TriangleMesh& m, double spacing, IrradiancePoints& out) {
    const std::size_t nt = m.triangle_count();
    std::vector<double> cum(nt + 1, 0.0);
    for (std::size_t t = 0; t < nt; ++t) cum[t + 1] = cum[t] + triangle_area(m, t);
    const double total = cum[nt];
    const auto n = static_cast<std::size_t>(std::ceil(total / (spacing * spacing)));
    const double da = total / static_cast<double>(n);
    std::size_t t = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const double target = (static_cast<double>(k) + 0.5) * da;  // systematic sampling of the area
        while (t + 1 < nt && cum[t + 1] < target) ++t;
        double u = frac(0.5 + kR2a * static_cast<double>(k)), v = frac(0.5 + kR2b * static_cast<double>(k));
        if (u + v > 1) {
            u = 1 - u;
            v = 1 - v;
        }
        const std::uint32_t* tri = &m.indices[3 * t];
        const double w = 1 - u - v;
        out.position.push_back(w * m.positions[tri[0]] + u * m.positions[tri[1]] + v * m.positions[tri[2]]);
        const Vec3 nrm = w * m.normals[tri[0]] + u * m.normals[tri[1]] + v * m.normals[tri[2]];
        out.normal.push_back(length(nrm) > 0 ? normalize(nrm) : Vec3(0, 0, 1));
        out.area.push_back(da);
    }
}

void add_sphere_points(const Sphere& s, double spacing, IrradiancePoints& out) {
    const double total = 4 * kPi * s.radius * s.radius;
    const auto n = static_cast<std::size_t>(std::ceil(total / (spacing * spacing)));
    const double golden = kPi * (3.0 - std::sqrt(5.0));  // Fibonacci lattice
    for (std::size_t k = 0; k < n; ++k) {
        const double z = 1 - 2 * (static_cast<double>(k) + 0.5) / static_cast<double>(n);
        const double r = std::sqrt(std::max(0.0, 1 - z * z)), phi = golden * static_cast<double>(k);
        const Vec3 nrm(r * std::cos(phi), r * std::sin(phi), z);
        out.position.push_back(s.center + s.radius * nrm);
        out.normal.push_back(nrm);
        out.area.push_back(total / static_cast<double>(n));
    }
}

std::size_t estimate_points(const Scene& scene, double spacing) {
    double area = 0;
    for (const auto& s : scene.shapes) {
        if (const auto* m = std::get_if<TriangleMesh>(&s)) {
            for (std::size_t t = 0; t < m->triangle_count(); ++t) area += triangle_area(*m, t);
        } else if (const auto* nm = std::get_if<NormalMap>(&s)) {
            throw InputError(nm->file +
                             ": a normal_map shape has no volume; the translucent model needs meshes or spheres");
        } else {
            const auto& sp = std::get<Sphere>(s);
            area += 4 * kPi * sp.radius * sp.radius;
        }
    }
    return static_cast<std::size_t>(area / (spacing * spacing)) + scene.shapes.size();
}

}  // namespace

IrradiancePoints sample_irradiance_points(const Scene& scene, const RayScene& rays, double spacing,
                                          std::size_t max_points, int ambient_rays) {
    MATFIT_CHECK(spacing > 0);
    if (const std::size_t n = estimate_points(scene, spacing); n > max_points) {
        std::ostringstream os;
        os << scene.file << ": the irradiance point spacing " << spacing * scene.unit_mm << " mm needs " << n
           << " points (about " << n * 200 / (1 << 20) << " MiB), more than the limit of " << max_points
           << "; raise --max-spacing or check unit_mm";
        throw InputError(os.str());
    }
    IrradiancePoints pts;
    pts.spacing = spacing;
    for (const auto& s : scene.shapes) {
        if (const auto* m = std::get_if<TriangleMesh>(&s))
            add_mesh_points(*m, spacing, pts);
        else if (const auto* sp = std::get_if<Sphere>(&s))
            add_sphere_points(*sp, spacing, pts);
    }
    pts.lights = scene.lights.size();
    pts.cos_light.assign(pts.size() * pts.lights, 0.0);
    pts.incident.assign(pts.size() * pts.lights, Rgb());
    if (ambient_rays > 0) pts.ambient.assign(pts.size(), {});
    parallel_for(
        pts.size(),
        [&](std::size_t i) {
            SurfaceHit h;
            h.position = pts.position[i];
            h.normal = h.geometric_normal = pts.normal[i];
            for (std::size_t l = 0; l < pts.lights; ++l) {
                const Incidence inc = incidence(scene.lights[l], h.position);
                const double c = dot(h.normal, inc.to_light);
                pts.incident[i * pts.lights + l] = inc.intensity;
                if (c > 0 && visible(rays, h, inc)) pts.cos_light[i * pts.lights + l] = c;
            }
            if (ambient_rays > 0) {
                const AmbientGeometry g = ambient_geometry(scene, rays, h, h.normal, ambient_rays);
                for (int b = 0; b < kAmbientBins; ++b) pts.ambient[i][b] = static_cast<float>(g.cosine[b]);
            }
        },
        256);
    return pts;
}

double ambient_transmitted(const std::array<float, kAmbientBins>& bins, double eta, bool diffuse_entry) {
    // Cached for the last eta (the reference renderer asks for one eta per material, point after point).
    thread_local double last_eta = -1;
    thread_local std::array<double, kAmbientBins> mean{};
    if (eta != last_eta) {
        mean = ambient_bin_means([eta](double mu) { return fresnel_ft(eta, mu); });
        last_eta = eta;
    }
    double sum = 0;
    for (int b = 0; b < kAmbientBins; ++b) sum += bins[b] * (diffuse_entry ? 1.0 : mean[b]);
    return sum;
}

std::vector<Rgb> point_irradiance(const IrradiancePoints& pts, double eta, bool diffuse_entry, const Rgb& ambient) {
    MATFIT_CHECK(ambient.is_black() || pts.ambient.size() == pts.size());
    std::vector<Rgb> e(pts.size());
    if (!ambient.is_black())
        for (std::size_t i = 0; i < pts.size(); ++i) e[i] = ambient * ambient_transmitted(pts.ambient[i], eta, diffuse_entry);
    for (std::size_t i = 0; i < pts.size(); ++i)
        for (std::size_t l = 0; l < pts.lights; ++l) {
            const double c = pts.cos_light[i * pts.lights + l];
            if (c <= 0) continue;
            const double t = diffuse_entry ? 1.0 : fresnel_ft(eta, c);
            e[i] += pts.incident[i * pts.lights + l] * (t * c);
        }
    return e;
}

IrradianceOctree::IrradianceOctree(const IrradiancePoints& pts) {
    m_order.resize(pts.size());
    for (std::uint32_t i = 0; i < m_order.size(); ++i) m_order[i] = i;
    m_pos = pts.position;  // indexed by point id while building; re-gathered in leaf order below
    m_nodes.reserve(pts.size() / 2 + 1);
    m_nodes.emplace_back();
    build(0, 0, static_cast<std::uint32_t>(pts.size()), 0);
    std::vector<Vec3> pos(pts.size());
    m_area.resize(pts.size());
    for (std::size_t k = 0; k < m_order.size(); ++k) {
        pos[k] = pts.position[m_order[k]];
        m_area[k] = pts.area[m_order[k]];
    }
    m_pos = std::move(pos);
    m_e_area.assign(pts.size(), Rgb());
    for (std::size_t n = m_nodes.size(); n-- > 0;) {  // children come after their parent
        Node& node = m_nodes[n];
        Vec3 by_area;
        node.area = 0;
        if (node.child_count == 0) {
            for (std::uint32_t k = node.first_point; k < node.first_point + node.point_count; ++k) {
                node.area += m_area[k];
                by_area += m_area[k] * m_pos[k];
            }
        } else {
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) {
                node.area += m_nodes[c].area;
                by_area += m_nodes[c].area * m_nodes[c].area_centroid;
            }
        }
        node.area_centroid = node.area > 0 ? by_area / node.area : 0.5 * (node.lo + node.hi);
        node.centroid = node.area_centroid;
    }
}

// Fills node `self` with points [begin, end) of m_order (reordering them), then its children.
void IrradianceOctree::build(std::uint32_t self, std::uint32_t begin, std::uint32_t end, int depth) {
    Bounds3 b;
    for (std::uint32_t k = begin; k < end; ++k) b.extend(m_pos[m_order[k]]);
    m_nodes[self].lo = b.lo;
    m_nodes[self].hi = b.hi;
    m_nodes[self].first_point = begin;
    m_nodes[self].point_count = end - begin;
    constexpr std::uint32_t kLeafSize = 8;
    if (end - begin <= kLeafSize || depth >= 24) return;
    const Vec3 mid = 0.5 * (b.lo + b.hi);
    auto octant = [&](std::uint32_t idx) {
        const Vec3& p = m_pos[idx];
        return (p.x > mid.x ? 1 : 0) | (p.y > mid.y ? 2 : 0) | (p.z > mid.z ? 4 : 0);
    };
    std::uint32_t bounds[9] = {};
    for (std::uint32_t k = begin; k < end; ++k) ++bounds[octant(m_order[k]) + 1];
    for (int o = 0; o < 8; ++o) bounds[o + 1] += bounds[o];
    int nonempty = 0;
    for (int o = 0; o < 8; ++o) nonempty += bounds[o + 1] > bounds[o];
    if (nonempty <= 1) return;  // coincident points: keep them as one leaf
    std::vector<std::uint32_t> sorted(end - begin);
    std::uint32_t fill[8];
    std::copy(bounds, bounds + 8, fill);
    for (std::uint32_t k = begin; k < end; ++k) sorted[fill[octant(m_order[k])]++] = m_order[k];
    std::copy(sorted.begin(), sorted.end(), m_order.begin() + begin);
    // Children are contiguous (flat tree, STYLE.md habit 9).
    const auto first = static_cast<std::uint32_t>(m_nodes.size());
    m_nodes.resize(m_nodes.size() + static_cast<std::size_t>(nonempty));
    m_nodes[self].first_child = first;
    m_nodes[self].child_count = static_cast<std::uint32_t>(nonempty);
    std::uint32_t slot = first;
    for (int o = 0; o < 8; ++o)
        if (bounds[o + 1] > bounds[o]) build(slot++, begin + bounds[o], begin + bounds[o + 1], depth + 1);
}

void IrradianceOctree::set_irradiance(const std::vector<Rgb>& irradiance) {
    MATFIT_CHECK_EQ(irradiance.size(), m_order.size());
    for (std::size_t k = 0; k < m_order.size(); ++k) m_e_area[k] = irradiance[m_order[k]] * m_area[k];
    // Children come after their parent, so a reverse sweep sees children first.
    for (std::size_t n = m_nodes.size(); n-- > 0;) {
        Node& node = m_nodes[n];
        node.irradiance_area = Rgb();
        Vec3 weighted;
        double wsum = 0;
        if (node.child_count == 0) {
            for (std::uint32_t k = node.first_point; k < node.first_point + node.point_count; ++k) {
                const double w = m_e_area[k].r + m_e_area[k].g + m_e_area[k].b;
                node.irradiance_area += m_e_area[k];
                weighted += w * m_pos[k];
                wsum += w;
            }
        } else {
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) {
                const Node& ch = m_nodes[c];
                const double w = ch.irradiance_area.r + ch.irradiance_area.g + ch.irradiance_area.b;
                node.irradiance_area += ch.irradiance_area;
                weighted += w * ch.centroid;
                wsum += w;
            }
        }
        // Irradiance-weighted centroid (Jensen & Buhler 2002); area-weighted where unlit.
        node.centroid = wsum > 0 ? weighted / wsum : node.area_centroid;
    }
}

IrradianceOctree::Sums IrradianceOctree::sum(const Vec3& x, const RadialProfile (&rd)[3], const Rgb& rd_cap,
                                             double unit_mm, double max_solid_angle) const {
    const double mm2 = unit_mm * unit_mm;
    Sums total;
    auto add = [&](double r_scene, const Rgb& e_area, double area) {
        const double r = r_scene * unit_mm;
        const Rgb w(std::min(rd[0].rd(r), rd_cap.r) * mm2, std::min(rd[1].rd(r), rd_cap.g) * mm2,
                    std::min(rd[2].rd(r), rd_cap.b) * mm2);
        total.irradiance += w * e_area;
        total.area += w * area;
    };
    visit_cut(
        x, max_solid_angle, [](const Node& n) -> const Vec3& { return n.centroid; },
        [&](std::uint32_t n, double d2) { add(std::sqrt(d2), m_nodes[n].irradiance_area, m_nodes[n].area); },
        [&](std::uint32_t k, double d2) { add(std::sqrt(d2), m_e_area[k], m_area[k]); });
    return total;
}

}  // namespace matfit
