// The paper's objective (sections 3.1, 3.2): per-pixel least squares between the target and a
// candidate render in BT.601 Y'CbCr of sRGB-encoded values, averaged over the pixels where the
// object is visible (optionally restricted by a mask). This is the only place where rendering
// and parameter vectors meet.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "matfit/core/image.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/optim/objective.h"
#include "matfit/render/renderer.h"

namespace matfit {

struct Target {
    std::string file;
    Image image;       // PNG/JPEG: the stored values in [0, 1]; EXR/PFM/HDR: linear radiance
    bool ldr = true;   // integer images: candidates are clamped to [0, 1] after exposure, as a sensor clips
    bool raw = false;  // an integer image holding linear values (raw camera data), not sRGB-encoded
    bool encoded() const { return ldr && !raw; }  // the stored values are display-encoded
    // Integer images: pixels with a channel at or above kClipLevel of full scale (clipped by the
    // sensor or the encoding); the objective leaves them out unless asked not to.
    std::vector<std::uint8_t> clipped;
    static constexpr double kClipLevel = 0.99;

    // The target's linear value (after exposure) at pixel p, and the whole image so (as renders are).
    Rgb linear(std::size_t p) const;
    Image linear_image() const;
};

// Loads a target photograph or render; its size must equal the camera's. `encoding`: "srgb" or
// "linear" for integer images (PNG/JPEG), "" for the default (srgb); EXR/PFM/HDR are always linear.
// Throws InputError on a size mismatch, NaN, infinite or negative pixels, or a bad encoding.
Target load_target(const std::string& path, const Camera& camera, const std::string& encoding = "");
// The same from an image in memory (the Python module's arrays): `integer_image` as a PNG/JPEG
// (values in [0, 1], display-encoded unless `encoding` is "linear"), else linear radiance as an EXR.
// `name` labels errors.
Target make_target(Image image, const std::string& name, bool integer_image, const Camera& camera,
                   const std::string& encoding = "");

// The pixels the objective averages over: visible (centre ray hits), inside the mask if one is
// given, and not in `excluded` (the target's clipped pixels) if that is non-empty.
std::vector<std::uint32_t> objective_pixels(std::span<const std::uint32_t> visible, std::span<const std::uint8_t> mask,
                                            std::span<const std::uint8_t> excluded = {});

// Display encoding as the objective applies it to a linear value (after exposure): the sRGB curve
// in single precision (srgb_encode_fast, within 1e-6 of the exact curve), clamped first for LDR targets.
inline EncodedRgb encode_for_comparison(const Rgb& linear, bool ldr) {
    return srgb_encode_fast(ldr ? clamp01(linear) : linear);
}

// What the uncertainty analysis and the intervals need of an objective besides its value: the
// residuals whose mean squared norm per pixel it is, and the pixel count.
class ResidualObjective : public optim::Objective {
public:
    // Per pixel 3 values (Y'CbCr differences), weighted so that their mean squared norm over
    // pixel_count() pixels is the objective.
    virtual std::vector<double> residuals(std::span<const double> free) const = 0;
    virtual std::size_t pixel_count() const = 0;
    // Spread each evaluation's pixels over the workers (optimisers that evaluate one at a time).
    virtual void set_parallel_pixels(bool on) = 0;
};

class ImageObjective final : public ResidualObjective {
public:
    // `cache` must hold exactly the objective's pixels; the objective keeps references to it and `space`.
    // `view`: which of the space's exposures applies (a multi-view fit's view index).
    ImageObjective(const ShadingCache& cache, const ParameterSpace& space, const Target& target, std::size_t view = 0);

    // Error of the free parameter vector (the optimiser's view).
    double operator()(std::span<const double> free) const override;
    // A batch: with at least as many candidates as workers, the pixel blocks spread over the
    // workers, each block shaded for every candidate while its terms are in cache (the tables are
    // read once, not once per candidate); otherwise one after another with each one's pixels
    // spread. The same errors bit for bit either way.
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override;
    // Error of a material.
    double error(const Material& m) const;

    std::size_t pixel_count() const override { return m_target.size(); }
    // Per pixel the candidate's Y'CbCr minus the target's (3 values a pixel, pixels in order):
    // error() is their mean squared norm. Pixels run in parallel; the result is deterministic.
    std::vector<double> residuals(std::span<const double> free) const override;
    // Sums are reduced in block order, so the error does not depend on the thread count.
    void set_parallel_pixels(bool on) override { m_parallel = on; }
    // The mean over the pixels of the target's |Y'CbCr|^2 (a view's signal, for its weight).
    double signal() const;

private:
    double error(const Material& m, bool parallel_pixels, double scale = 1.0, const Rgb* ambient = nullptr) const;
    double block_error(std::size_t begin, std::span<const Rgb> block, double scale) const;  // sum over the block
    double error_of(std::span<const double> free, bool parallel_pixels) const;

    const ShadingCache& m_cache;
    const ParameterSpace& m_space;
    std::vector<YCbCr> m_target;
    bool m_ldr;
    bool m_parallel = false;
    std::size_t m_view = 0;
};

// One view of a fit (issue 17): the cache of its pixels, its target and its weight in the combined
// objective.
struct FitView {
    const ShadingCache* cache = nullptr;
    const Target* target = nullptr;
    double weight = 1;
};

// The views' weights from their signals s_v: w_v = mean(s) / (V s_v) (0 for a zero signal); 1 for one view.
std::vector<double> view_weights(std::span<const double> signals);

// Several views of one material: f = sum_v w_v f_v, each f_v the view's mean squared Y'CbCr error,
// with w_v = s / (V s_v), s_v the view's mean |Y'CbCr target|^2 and s their mean: each view counts
// as much as the others relative to its own signal (a dark back-lit view still counts), and one
// view is exactly its ImageObjective (w = 1).
class MultiViewObjective final : public ResidualObjective {
public:
    // `caches` and `targets` pair up; every reference is kept.
    MultiViewObjective(std::span<const ShadingCache* const> caches, std::span<const Target* const> targets,
                       const ParameterSpace& space);
    double operator()(std::span<const double> free) const override;
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override;
    // Each view's residuals times sqrt(w_v N / N_v), one after another (N the pixels of all views).
    std::vector<double> residuals(std::span<const double> free) const override;
    std::size_t pixel_count() const override { return m_pixels; }
    void set_parallel_pixels(bool on) override;

    std::size_t view_count() const { return m_views.size(); }
    const ImageObjective& view_objective(std::size_t v) const { return *m_objectives[v]; }
    const std::vector<FitView>& views() const { return m_views; }

private:
    std::vector<FitView> m_views;
    std::vector<std::unique_ptr<ImageObjective>> m_objectives;
    std::size_t m_pixels = 0;
};

}  // namespace matfit
