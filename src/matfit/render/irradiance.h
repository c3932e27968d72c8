// Irradiance sample points and the Jensen-Buhler 2002 hierarchy ("A rapid hierarchical rendering
// technique for translucent materials"): points spread evenly over the object's surface, their
// irradiance computed once, an octree whose nodes keep total area, area-weighted irradiance and
// the irradiance-weighted centroid, and a per-pixel descent that uses a node's aggregate once it
// subtends less than a solid-angle threshold. Distances here are in scene units; the dipole's
// millimetres enter through `unit_mm` in the evaluation.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "matfit/core/error.h"
#include "matfit/render/ambient.h"
#include "matfit/render/bssrdf.h"
#include "matfit/render/profile.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

struct IrradiancePoints {
    std::vector<Vec3> position, normal;  // scene units; unit normals
    std::vector<double> area;            // dA_i, scene units^2
    double spacing = 0;                  // mean distance between neighbours, scene units
    // Material-independent lighting, per point and light (index point * lights + light):
    std::vector<double> cos_light;  // max(0, n_i . w_l), 0 where the shadow ray is blocked
    std::vector<Rgb> incident;      // I_l at the point
    std::size_t lights = 0;
    // Per point, the ambient light's cosine integral in bins (render/ambient.h); empty unless asked for.
    std::vector<std::array<float, kAmbientBins>> ambient;

    std::size_t size() const { return position.size(); }
};

// About one point per spacing^2 of surface: area-stratified over triangles (systematic sampling of
// the cumulative area, R2 sequence inside each triangle) and a Fibonacci lattice on spheres.
// Throws InputError if more than `max_points` would be needed. ambient_rays > 0: also the ambient
// light's binned cosine integral per point, from that many occlusion rays.
IrradiancePoints sample_irradiance_points(const Scene& scene, const RayScene& rays, double spacing,
                                          std::size_t max_points, int ambient_rays = 0);

// E_i per point (paper eq. 4's E): sum over lights of v Ft(eta, cos theta_i) cos theta_i I_l, or
// without the angular Fresnel factor for the "diffuse" entry convention; plus, for an ambient
// radiance La (the points need their ambient bins), La int V Ft(eta, cos) cos dw.
std::vector<Rgb> point_irradiance(const IrradiancePoints& pts, double eta, bool diffuse_entry, const Rgb& ambient = {});

// The binned ambient cosine integral with the entry transmittance: sum_b bins[b] mean_b(Ft(eta, mu)),
// the mean over each bin weighted by mu (render/ambient.h); Ft = 1 with diffuse entry.
double ambient_transmitted(const std::array<float, kAmbientBins>& bins, double eta, bool diffuse_entry);

class IrradianceOctree {
public:
    explicit IrradianceOctree(const IrradiancePoints& pts);

    // Recomputes the node aggregates for a new irradiance (same points, same structure).
    void set_irradiance(const std::vector<Rgb>& irradiance);

    struct Sums {
        Rgb irradiance;  // sum_i Rd(|x - x_i|) E_i dA_i per channel (eq. 4's integral), dA in mm^2
        Rgb area;        // sum_i Rd(|x - x_i|) dA_i: the same sum for a constant unit irradiance
    };
    // max_solid_angle <= 0 visits every point (brute force). `rd_cap` (per mm^2, per channel) bounds
    // the kernel: a point's weight is min(Rd(r), rd_cap) dA (see DipoleRenderer::set_material).
    Sums sum(const Vec3& x, const RadialProfile (&rd)[3], const Rgb& rd_cap, double unit_mm,
             double max_solid_angle) const;

    struct Node {
        Vec3 lo, hi;          // bounds of the node's points
        Vec3 centroid;        // irradiance-weighted centroid (set_irradiance)
        Vec3 area_centroid;   // area-weighted centroid (material independent)
        double area = 0;      // sum dA
        Rgb irradiance_area;  // sum E dA
        std::uint32_t first_child = 0, child_count = 0;
        std::uint32_t first_point = 0, point_count = 0;  // into the reordered points
    };
    const std::vector<Node>& nodes() const { return m_nodes; }
    // Point ids in leaf order: node n holds order()[first_point, first_point + point_count).
    const std::vector<std::uint32_t>& order() const { return m_order; }
    // Point positions in leaf order (on_point's k).
    const std::vector<Vec3>& leaf_positions() const { return m_pos; }

    // The Jensen-Buhler descent from x: a node whose box does not contain x and that subtends less
    // than max_solid_angle (area / |x - centroid(node)|^2) is used whole, on_node(node, d^2);
    // leaves are opened, on_point(leaf-order index k, d^2). Squared distances, in scene units^2
    // (the cache bins them by log r = log(d^2) / 2 without a square root).
    // max_solid_angle <= 0 opens every node (brute force).
    template <class Centroid, class OnNode, class OnPoint>
    void visit_cut(const Vec3& x, double max_solid_angle, Centroid&& centroid, OnNode&& on_node,
                   OnPoint&& on_point) const;

    // The same descent for every point within `radius` of x at once (neighbouring shading points):
    // a node is used whole where it would be for each of them, its box grown by radius not
    // containing x and area < max_solid_angle (|x - centroid| - radius)^2 (the squared distances
    // passed on are x's). For each of those points the result refines its own cut (the same
    // entries or finer ones); radius 0 is visit_cut. With a finite `reach`, a node whose box lies
    // wholly beyond it from x is skipped with all it holds: the entries within reach of x are then
    // those of the whole cut, in the same order (an entry's centroid lies inside its node's box).
    template <class Centroid, class OnNode, class OnPoint>
    void visit_cut_group(const Vec3& x, double radius, double max_solid_angle, Centroid&& centroid, OnNode&& on_node,
                         OnPoint&& on_point, double reach = std::numeric_limits<double>::infinity()) const;

private:
    static double box_distance2(const Node& n, const Vec3& x) {  // 0 inside
        auto gap = [](double v, double lo, double hi) { return v < lo ? lo - v : v > hi ? v - hi : 0.0; };
        const double dx = gap(x.x, n.lo.x, n.hi.x), dy = gap(x.y, n.lo.y, n.hi.y), dz = gap(x.z, n.lo.z, n.hi.z);
        return dx * dx + dy * dy + dz * dz;
    }
    static bool box_contains(const Node& n, const Vec3& x, double grow = 0) {  // grow 0: exact (x -+ 0 = x)
        return x.x >= n.lo.x - grow && x.x <= n.hi.x + grow && x.y >= n.lo.y - grow && x.y <= n.hi.y + grow &&
               x.z >= n.lo.z - grow && x.z <= n.hi.z + grow;
    }
    void build(std::uint32_t self, std::uint32_t begin, std::uint32_t end, int depth);
    std::vector<Node> m_nodes;
    std::vector<std::uint32_t> m_order;  // point indices, leaf-contiguous
    std::vector<Vec3> m_pos;             // positions in m_order
    std::vector<double> m_area;
    std::vector<Rgb> m_e_area;  // E dA in m_order
};

template <class Centroid, class OnNode, class OnPoint>
void IrradianceOctree::visit_cut(const Vec3& x, double max_solid_angle, Centroid&& centroid, OnNode&& on_node,
                                 OnPoint&& on_point) const {
    visit_cut_group(x, 0.0, max_solid_angle, centroid, on_node, on_point);
}

template <class Centroid, class OnNode, class OnPoint>
void IrradianceOctree::visit_cut_group(const Vec3& x, double radius, double max_solid_angle, Centroid&& centroid,
                                       OnNode&& on_node, OnPoint&& on_point, double reach) const {
    std::uint32_t stack[256];
    int top = 0;
    stack[top++] = 0;
    const bool bounded = reach < std::numeric_limits<double>::infinity();
    const double reach2 = reach * reach;
    while (top > 0) {
        const std::uint32_t id = stack[--top];
        const Node& node = m_nodes[id];
        if (node.point_count == 0) continue;
        if (bounded && box_distance2(node, x) > reach2) continue;
        if (node.child_count == 0) {
            for (std::uint32_t k = node.first_point; k < node.first_point + node.point_count; ++k)
                on_point(k, length_squared(x - m_pos[k]));
            continue;
        }
        if (max_solid_angle > 0 && !box_contains(node, x, radius)) {
            const double d2 = length_squared(x - centroid(node));
            double near2 = d2;  // the least squared distance from a point of the group
            if (radius > 0) {
                const double d = std::sqrt(d2) - radius;
                near2 = d > 0 ? d * d : 0.0;
            }
            if (node.area < max_solid_angle * near2) {
                on_node(id, d2);
                continue;
            }
        }
        for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) {
            MATFIT_CHECK_LT(top, 256);
            stack[top++] = c;
        }
    }
}

}  // namespace matfit
