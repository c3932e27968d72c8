#include "matfit/fit/objective.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/fast_math.h"
#include "matfit/core/parallel.h"

namespace matfit {

Rgb Target::linear(std::size_t p) const {
    const Rgb v = image.at(p);
    return encoded() ? srgb_decode(EncodedRgb{v.r, v.g, v.b}) : v;
}

Image Target::linear_image() const {
    Image out(image.width, image.height);
    for (std::size_t p = 0; p < out.size(); ++p) out.set(p, linear(p));
    return out;
}

namespace {

// The encoding a target's values are read with: integer images are display-encoded ("srgb", the
// default) or raw ("linear"); floating-point images hold linear radiance.
void check_target_encoding(const std::string& name, bool integer_image, const std::string& encoding) {
    if (!encoding.empty() && encoding != "srgb" && encoding != "linear")
        throw InputError("--target-encoding: '" + encoding + "': expected 'srgb' or 'linear'");
    if (!integer_image && encoding == "srgb")
        throw_input_error(name, "", "--target-encoding srgb: EXR, PFM and HDR images hold linear values");
}

}  // namespace

Target make_target(Image image, const std::string& name, bool integer_image, const Camera& camera,
                   const std::string& encoding) {
    check_target_encoding(name, integer_image, encoding);
    Target t;
    t.file = name;
    t.ldr = integer_image;
    t.raw = t.ldr && encoding == "linear";
    t.image = std::move(image);
    if (t.image.width != camera.width || t.image.height != camera.height) {
        std::ostringstream os;
        os << "target is " << t.image.width << "x" << t.image.height << " but the camera is " << camera.width << "x"
           << camera.height << " (camera.width, camera.height in the scene)";
        throw_input_error(name, "", os.str());
    }
    for (std::size_t i = 0; i < t.image.pixels.size(); ++i) {
        const float v = t.image.pixels[i];
        if (!std::isfinite(v) || v < 0) {
            const std::size_t p = i / 3;
            std::ostringstream os;
            os << "pixel (" << p % t.image.width << ", " << p / t.image.width << ") channel "
               << "RGB"[i % 3] << " is " << v << ", expected a finite value >= 0";
            throw_input_error(name, "", os.str());
        }
    }
    if (t.ldr) {
        t.clipped.assign(t.image.size(), 0);
        for (std::size_t p = 0; p < t.image.size(); ++p) {
            const Rgb v = t.image.at(p);
            t.clipped[p] = std::max({v.r, v.g, v.b}) >= Target::kClipLevel;
        }
    }
    return t;
}

Target load_target(const std::string& path, const Camera& camera, const std::string& encoding) {
    const bool integer_image = !is_linear_format(image_format_from_path(path));
    check_target_encoding(path, integer_image, encoding);  // before reading the file
    return make_target(read_image(path), path, integer_image, camera, encoding);
}

std::vector<std::uint32_t> objective_pixels(std::span<const std::uint32_t> visible, std::span<const std::uint8_t> mask,
                                            std::span<const std::uint8_t> excluded) {
    std::vector<std::uint32_t> out;
    for (std::uint32_t p : visible)
        if ((mask.empty() || mask[p]) && (excluded.empty() || !excluded[p])) out.push_back(p);
    return out;
}

ImageObjective::ImageObjective(const ShadingCache& cache, const ParameterSpace& space, const Target& target,
                               std::size_t view)
    : m_cache(cache), m_space(space), m_ldr(target.ldr), m_view(view) {
    // Compared in display space: encoded targets as stored, linear ones through the same encoding
    // (and, for integer images, the same clamp) as the candidates.
    m_target.reserve(cache.size());
    for (std::uint32_t p : cache.pixels()) {
        const Rgb v = target.image.at(p);
        const EncodedRgb e = target.encoded() ? EncodedRgb{v.r, v.g, v.b} : encode_for_comparison(v, target.ldr);
        m_target.push_back(to_ycbcr(e));
    }
}

double ImageObjective::error(const Material& m) const { return error(m, m_parallel); }

double ImageObjective::error_of(std::span<const double> free, bool parallel_pixels) const {
    const std::vector<double> full = m_space.expand(free);
    const std::optional<Rgb> ambient = m_space.ambient(full);
    return error(m_space.to_material(full), parallel_pixels, m_space.exposure(full, m_view), ambient ? &*ambient : nullptr);
}

namespace {

// Per pixel |Y'CbCr(sRGB(scale c_k)) - t_k|^2 into d[k], for values in [0, 1] (clamped to 1 first
// for LDR targets) exactly as encode_for_comparison and to_ycbcr compute them (srgb_encode_unit,
// then double precision), written so that the loop vectorises (in the AVX2 clone the encoding
// 8-wide). Returns false when a value lies above 1 (an HDR target's highlight), which the caller
// then encodes with the exact curve.
MATFIT_TARGET_CLONES
bool block_distances(const Rgb* __restrict c, const YCbCr* __restrict t, std::size_t n, double scale, bool ldr,
                     double* __restrict d) {
    const int hdr = ldr ? 0 : 1;
    int high = 0;
    auto encode = [&](double x) {
        high |= hdr & static_cast<int>(x > 1.0);
        return static_cast<double>(srgb_encode_unit(static_cast<float>(x)));
    };
    for (std::size_t k = 0; k < n; ++k) {
        const double r = encode(c[k].r * scale), g = encode(c[k].g * scale), b = encode(c[k].b * scale);
        const double y = bt601::kR * r + bt601::kG * g + bt601::kB * b;  // to_ycbcr, inlined for the vectoriser
        const double dy = y - t[k].y, db = (b - y) * bt601::kInvCb - t[k].cb, dr = (r - y) * bt601::kInvCr - t[k].cr;
        d[k] = dy * dy + db * db + dr * dr;
    }
    return high == 0;
}

}  // namespace

double ImageObjective::block_error(std::size_t begin, std::span<const Rgb> block, double scale) const {
    double d[ShadingCache::kBlock];
    double sum = 0;
    MATFIT_CHECK(block.size() <= ShadingCache::kBlock);
    if (block_distances(block.data(), &m_target[begin], block.size(), scale, m_ldr, d)) {
        // Eight running sums (pixel k into sum k mod 8), added pairwise: a fixed order, without the
        // latency of one long chain of dependent additions.
        double lane[8] = {};
        std::size_t k = 0;
        for (; k + 8 <= block.size(); k += 8)
            for (int j = 0; j < 8; ++j) lane[j] += d[k + j];
        for (; k < block.size(); ++k) lane[k % 8] += d[k];
        return ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
    }
    for (std::size_t k = 0; k < block.size(); ++k)
        sum += squared_distance(to_ycbcr(encode_for_comparison(block[k] * scale, m_ldr)), m_target[begin + k]);
    return sum;
}

double ImageObjective::error(const Material& m, bool parallel_pixels, double scale, const Rgb* ambient) const {
    if (m_target.empty()) return 0;
    // Fused: each block of shaded pixels is compared while in cache; no candidate image is kept.
    // Per-block partial sums, added in block order: the same result serial or parallel.
    // (A local vector: the blocks may run on other threads, which a thread_local would not reach.)
    std::vector<double> partial((m_target.size() + ShadingCache::kBlock - 1) / ShadingCache::kBlock, 0.0);
    m_cache.shade_blocks(
        m,
        [&](std::size_t begin, std::span<const Rgb> block) {
            partial[begin / ShadingCache::kBlock] = block_error(begin, block, scale);
        },
        parallel_pixels, ambient);
    double sum = 0;
    for (double p : partial) sum += p;
    return sum / static_cast<double>(m_target.size());
}

double ImageObjective::operator()(std::span<const double> free) const { return error_of(free, m_parallel); }

std::vector<double> ImageObjective::residuals(std::span<const double> free) const {
    std::vector<double> out(3 * m_target.size());
    const std::vector<double> full = m_space.expand(free);
    const double scale = m_space.exposure(full, m_view);
    const std::optional<Rgb> ambient = m_space.ambient(full);
    m_cache.shade_blocks(
        m_space.to_material(full),
        [&](std::size_t begin, std::span<const Rgb> block) {
            for (std::size_t k = 0; k < block.size(); ++k) {
                const YCbCr c = to_ycbcr(encode_for_comparison(block[k] * scale, m_ldr)), &t = m_target[begin + k];
                double* r = &out[3 * (begin + k)];
                r[0] = c.y - t.y;
                r[1] = c.cb - t.cb;
                r[2] = c.cr - t.cr;
            }
        },
        true, ambient ? &*ambient : nullptr);
    return out;
}

void ImageObjective::evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const {
    MATFIT_CHECK_EQ(xs.size(), out.size());
    if (m_target.empty()) {
        std::fill(out.begin(), out.end(), 0.0);
    } else if (xs.size() >= static_cast<std::size_t>(worker_threads())) {
        // A generation: the blocks in parallel, each shaded for every candidate while its terms
        // are in cache; per candidate the same block sums in the same order as error(), so the
        // same errors bit for bit.
        std::vector<Material> ms;
        std::vector<double> scales;
        std::vector<Rgb> ambient;
        for (const auto& x : xs) {
            const std::vector<double> full = m_space.expand(x);
            ms.push_back(m_space.to_material(full));
            scales.push_back(m_space.exposure(full, m_view));
            if (const auto a = m_space.ambient(full)) ambient.push_back(*a);
        }
        const std::size_t blocks = (m_target.size() + ShadingCache::kBlock - 1) / ShadingCache::kBlock;
        std::vector<double> partial(xs.size() * blocks, 0.0);
        m_cache.shade_blocks_many(
            ms,
            [&](std::size_t i, std::size_t begin, std::span<const Rgb> block) {
                partial[i * blocks + begin / ShadingCache::kBlock] = block_error(begin, block, scales[i]);
            },
            true, ambient);
        for (std::size_t i = 0; i < xs.size(); ++i) {
            double sum = 0;
            for (std::size_t b = 0; b < blocks; ++b) sum += partial[i * blocks + b];
            out[i] = sum / static_cast<double>(m_target.size());
        }
    } else {
        for (std::size_t i = 0; i < xs.size(); ++i) out[i] = error_of(xs[i], true);
    }
}

double ImageObjective::signal() const {
    double sum = 0;
    for (const YCbCr& t : m_target) sum += t.y * t.y + t.cb * t.cb + t.cr * t.cr;
    return m_target.empty() ? 0.0 : sum / static_cast<double>(m_target.size());
}

std::vector<double> view_weights(std::span<const double> signals) {
    if (signals.size() == 1) return {1.0};
    double mean = 0;
    for (double s : signals) mean += s / static_cast<double>(signals.size());
    std::vector<double> w;
    for (double s : signals) w.push_back(s > 0 ? mean / (static_cast<double>(signals.size()) * s) : 0.0);
    return w;
}

MultiViewObjective::MultiViewObjective(std::span<const ShadingCache* const> caches,
                                       std::span<const Target* const> targets, const ParameterSpace& space) {
    MATFIT_CHECK_EQ(caches.size(), targets.size());
    MATFIT_CHECK(!caches.empty());
    std::vector<double> signal;
    for (std::size_t v = 0; v < caches.size(); ++v) {
        m_objectives.push_back(std::make_unique<ImageObjective>(*caches[v], space, *targets[v], v));
        m_views.push_back(FitView{caches[v], targets[v], 1.0});
        signal.push_back(m_objectives.back()->signal());
        m_pixels += m_objectives.back()->pixel_count();
    }
    const std::vector<double> w = view_weights(signal);
    for (std::size_t v = 0; v < m_views.size(); ++v) m_views[v].weight = w[v];
}

double MultiViewObjective::operator()(std::span<const double> free) const {
    if (m_views.size() == 1) return (*m_objectives[0])(free);
    double sum = 0;
    for (std::size_t v = 0; v < m_views.size(); ++v) sum += m_views[v].weight * (*m_objectives[v])(free);
    return sum;
}

void MultiViewObjective::evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const {
    m_objectives[0]->evaluate(xs, out);
    if (m_views.size() == 1) return;
    for (double& e : out) e *= m_views[0].weight;
    std::vector<double> part(xs.size());
    for (std::size_t v = 1; v < m_views.size(); ++v) {
        m_objectives[v]->evaluate(xs, part);
        for (std::size_t i = 0; i < xs.size(); ++i) out[i] += m_views[v].weight * part[i];
    }
}

std::vector<double> MultiViewObjective::residuals(std::span<const double> free) const {
    if (m_views.size() == 1) return m_objectives[0]->residuals(free);
    std::vector<double> out;
    out.reserve(3 * m_pixels);
    for (std::size_t v = 0; v < m_views.size(); ++v) {
        const double n_v = static_cast<double>(std::max<std::size_t>(1, m_objectives[v]->pixel_count()));
        const double scale = std::sqrt(m_views[v].weight * static_cast<double>(m_pixels) / n_v);
        for (double r : m_objectives[v]->residuals(free)) out.push_back(r * scale);
    }
    return out;
}

void MultiViewObjective::set_parallel_pixels(bool on) {
    for (auto& o : m_objectives) o->set_parallel_pixels(on);
}

}  // namespace matfit
