// The Python module's native part, `matfit._matfit` (docs/python.md): the same library calls as
// the CLI (fitting::fit, render, load_scene, export), numpy images in and out, a progress callback
// that can stop a fit, the GIL released while matfit works, InputError as matfit.MatfitError (a
// ValueError). python/matfit/__init__.py is the public face; this file only wires.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "matfit/core/parallel.h"
#include "matfit/export/export.h"
#include "matfit/fit/objective.h"
#include "matfit/fitting/fit.h"
#include "matfit/optim/objective.h"
#include "matfit/render/material_io.h"
#include "matfit/render/presets.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace py = pybind11;
using namespace matfit;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// A material as Python holds it: opaque (pybind11's std::variant caster would otherwise turn
// matfit::Material into its alternatives, which Python has no types for).
struct MaterialHandle {
    Material value;
};

// An image as a float32 numpy array H x W x 3 (a copy the array owns).
FloatArray to_array(const Image& img) {
    FloatArray a({img.height, img.width, 3});
    std::memcpy(a.mutable_data(), img.pixels.data(), img.pixels.size() * sizeof(float));
    return a;
}

// H x W x 3 (or H x W: grey) float array to an Image; MatfitError for any other shape.
Image from_array(const FloatArray& a, const std::string& name) {
    const auto shape = a.request().shape;
    if (!(shape.size() == 3 && shape[2] == 3) && shape.size() != 2)
        throw InputError(name + ": expected an array of shape (height, width, 3) or (height, width)");
    Image img(static_cast<int>(shape[1]), static_cast<int>(shape[0]));
    const float* p = a.data();
    for (std::size_t i = 0; i < img.size(); ++i)
        for (int c = 0; c < 3; ++c) img.pixels[3 * i + c] = shape.size() == 3 ? p[3 * i + c] : p[i];
    return img;
}

template <class T>
T get(const py::handle& v, const std::string& key) {
    try {
        return v.cast<T>();
    } catch (const py::cast_error&) {
        throw InputError(key + ": " + std::string(py::str(py::type::of(v).attr("__name__"))) +
                         " is not a valid value");
    }
}

// A fit's options from Python keywords, named as the CLI's flags with underscores. Unknown names
// are refused with a suggestion (a typo must not silently mean "default").
fitting::FitOptions fit_options(const py::dict& kw) {
    fitting::FitOptions o;
    std::string model = "phong", components, entry, init = "paper";
    const std::vector<std::string> known = {
        "model", "components", "entry_transmission", "init", "optimizer", "max_evaluations", "fix",
        "fit_exposure", "fit_ambient", "keep_clipped", "spp", "threads", "pixel_noise", "model_error",
        "profile", "no_profile", "outdir", "progress_every", "force", "population", "generations",
        "replacement", "crossover", "mutation", "mutation_range", "target_error", "time_limit", "seed",
        "max_solid_angle", "max_spacing", "max_cache_mib"};
    for (const auto& [k, v] : kw) {
        const std::string key = py::str(k);
        if (std::find(known.begin(), known.end(), key) == known.end()) {
            std::string msg = "fit: unknown option '" + key + "'";
            if (const auto s = closest_match(key, known); !s.empty()) msg += "; did you mean '" + s + "'?";
            throw InputError(msg);
        }
        if (v.is_none()) continue;
        if (key == "model") model = get<std::string>(v, key);
        else if (key == "components") components = get<std::string>(v, key);
        else if (key == "entry_transmission") entry = get<std::string>(v, key);
        else if (key == "init") init = get<std::string>(v, key);
        else if (key == "optimizer") o.optimizer = get<std::string>(v, key);
        else if (key == "max_evaluations") o.max_evaluations = get<std::size_t>(v, key);
        else if (key == "fix") o.fixes = get<std::vector<std::string>>(v, key);
        else if (key == "fit_exposure") o.fit_exposure = get<bool>(v, key);
        else if (key == "fit_ambient") o.fit_ambient = get<bool>(v, key);
        else if (key == "keep_clipped") o.keep_clipped = get<bool>(v, key);
        else if (key == "spp") o.render.samples_per_pixel = get<int>(v, key);
        else if (key == "threads") o.threads = get<int>(v, key);
        else if (key == "pixel_noise") o.pixel_noise = get<double>(v, key);
        else if (key == "model_error") o.model_error = get<double>(v, key);
        else if (key == "profile") o.profile = get<bool>(v, key);
        else if (key == "no_profile") o.profile = !get<bool>(v, key);
        else if (key == "outdir") o.output_dir = get<std::string>(v, key);
        else if (key == "progress_every") o.progress_every = get<int>(v, key);
        else if (key == "force") o.overwrite = get<bool>(v, key);
        else if (key == "population") o.ga.population = get<int>(v, key);
        else if (key == "generations") o.ga.generations = get<int>(v, key);
        else if (key == "replacement") o.ga.replacement = get<double>(v, key);
        else if (key == "crossover") o.ga.crossover = get<double>(v, key);
        else if (key == "mutation") o.ga.mutation = get<double>(v, key);
        else if (key == "mutation_range") o.ga.mutation_range = get<double>(v, key);
        else if (key == "target_error") o.ga.target_error = get<double>(v, key);
        else if (key == "time_limit") o.ga.time_limit_s = get<double>(v, key);
        else if (key == "seed") o.ga.seed = get<std::uint64_t>(v, key);
        else if (key == "max_solid_angle") o.render.dipole.max_solid_angle = get<double>(v, key);
        else if (key == "max_spacing") o.render.dipole.max_spacing_mm = get<double>(v, key);
        else if (key == "max_cache_mib") o.render.dipole_cache.max_mib = get<double>(v, key);
    }
    o.model = fitting::fit_model(model, components, entry);
    o.init = fitting::parse_init(init);
    fitting::check_options(o);
    return o;
}

// A view as Python hands it over: scene, target, optional mask (H x W, nonzero in the objective)
// and its own keep_clipped.
struct PyView {
    std::shared_ptr<Scene> scene;
    std::shared_ptr<Target> target;
    std::vector<std::uint8_t> mask;
    std::optional<bool> keep_clipped;
};

// Runs the fit with the GIL released. The callback (evaluations, best error, best parameters,
// elapsed seconds) runs with the GIL held, on generation and evaluation events; returning False
// stops the fit with the best so far. A KeyboardInterrupt (or any exception the callback raises)
// stops it the same way and is raised again once the fit has returned.
py::tuple run_fit(const std::vector<PyView>& views, const py::dict& kw, std::optional<MaterialHandle> truth,
                  const py::object& callback) {
    if (views.empty()) throw InputError("fit: no view (give a scene and a target, or views=[...])");
    const fitting::FitOptions options = fit_options(kw);
    fitting::FitInputs inputs{.scene = *views[0].scene,
                              .target = *views[0].target,
                              .scene_file = views[0].scene->file,
                              .mask = views[0].mask,
                              .truth = truth ? std::optional<Material>(truth->value) : std::nullopt,
                              .keep_clipped = views[0].keep_clipped};
    for (std::size_t v = 1; v < views.size(); ++v)
        inputs.more_views.push_back({.scene = views[v].scene.get(),
                                     .target = views[v].target.get(),
                                     .scene_file = views[v].scene->file,
                                     .mask = views[v].mask,
                                     .keep_clipped = views[v].keep_clipped});

    std::atomic<bool> stop{false};
    std::optional<py::error_already_set> raised;
    const auto t0 = std::chrono::steady_clock::now();
    const std::thread::id caller = std::this_thread::get_id();
    double best_error = std::numeric_limits<double>::infinity();  // over every stage (each reports its own)
    const bool has_callback = !callback.is_none();
    auto progress = [&](const fitting::Progress& p) {
        using Event = fitting::Progress::Event;
        if (p.event != Event::generation && p.event != Event::evaluation) return true;
        const bool on_caller = std::this_thread::get_id() == caller;
        // Without a callback only the caller's thread has anything to do (signals): the workers'
        // events do not take the GIL.
        if (!has_callback && !on_caller) return !stop.load();
        const py::gil_scoped_acquire gil;
        if (raised) return false;
        try {
            // Signals are delivered to the main thread: check them where the fit was called.
            if (on_caller && PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!has_callback) return true;
            py::dict best;
            for (const auto& [name, value] : p.best_parameters()) best[py::str(name)] = value;
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            best_error = std::min(best_error, p.best_error);
            const py::object r = callback(p.total_evaluations, best_error, best, elapsed);
            if (!r.is_none() && !r.cast<bool>()) stop = true;
        } catch (py::error_already_set& e) {
            raised = std::move(e);
            stop = true;
        }
        return !stop.load();
    };
    fitting::FitSummary summary;
    {
        const py::gil_scoped_release release;
        const ThreadLimit limit(options.threads);
        summary = fitting::fit(inputs, options, progress, &stop);
    }
    if (raised) throw std::move(*raised);
    return py::make_tuple(summary.to_json().dump(), MaterialHandle{summary.material});
}

}  // namespace

PYBIND11_MODULE(_matfit, m) {
    m.doc() = "matfit's native part (use the matfit package: docs/python.md)";
    static py::exception<InputError> matfit_error(m, "MatfitError", PyExc_ValueError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const InputError& e) {
            PyErr_SetString(matfit_error.ptr(), e.what());
        } catch (const optim::InvalidArgument& e) {
            PyErr_SetString(matfit_error.ptr(), e.what());
        }
    });

    py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "a scene (camera, lights, shapes): load_scene()")
        .def_property_readonly("width", [](const Scene& s) { return s.camera.width; })
        .def_property_readonly("height", [](const Scene& s) { return s.camera.height; })
        .def_property_readonly("file", [](const Scene& s) { return s.file; })
        .def("__repr__", [](const Scene& s) {
            return "<matfit.Scene " + s.file + " " + std::to_string(s.camera.width) + "x" +
                   std::to_string(s.camera.height) + ">";
        });
    py::class_<MaterialHandle>(m, "Material", "a material of one model: load_material()")
        .def_property_readonly("model", [](const MaterialHandle& h) { return std::string(model_name(h.value)); })
        .def("to_json", [](const MaterialHandle& h) { return material_to_json(h.value).dump(); })
        .def("__repr__",
             [](const MaterialHandle& h) { return "<matfit.Material " + material_to_json(h.value).dump() + ">"; });
    py::class_<Target, std::shared_ptr<Target>>(m, "Target", "a target image as the objective sees it");

    m.def("load_scene", [](const std::string& path) { return std::make_shared<Scene>(load_scene(path)); },
          py::arg("path"));
    m.def("parse_scene",
          [](const std::string& text, const std::string& name, const std::string& base_dir) {
              return std::make_shared<Scene>(parse_scene(text, name, base_dir));
          },
          py::arg("text"), py::arg("name"), py::arg("base_dir"));
    m.def("load_material", [](const std::string& spec) { return MaterialHandle{load_material(spec)}; },
          py::arg("spec"), "a path to a material file, or inline JSON text");
    m.def("load_target",
          [](const std::string& path, const Scene& scene, const std::string& encoding) {
              return std::make_shared<Target>(load_target(path, scene.camera, encoding));
          },
          py::arg("path"), py::arg("scene"), py::arg("encoding") = "");
    m.def("target_from_array",
          [](const FloatArray& a, const Scene& scene, const std::string& encoding, bool integer_image,
             const std::string& name) {
              return std::make_shared<Target>(make_target(from_array(a, name), name, integer_image, scene.camera,
                                                          encoding));
          },
          py::arg("array"), py::arg("scene"), py::arg("encoding"), py::arg("integer_image"), py::arg("name"));
    m.def("mask_from_array", [](const FloatArray& a, const Scene& scene) {
        const Image img = from_array(a, "mask");
        if (img.width != scene.camera.width || img.height != scene.camera.height)
            throw InputError("mask: " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                             " but the camera is " + std::to_string(scene.camera.width) + "x" +
                             std::to_string(scene.camera.height));
        std::vector<std::uint8_t> mask(img.size());
        for (std::size_t i = 0; i < img.size(); ++i) mask[i] = img.pixels[3 * i] > 0;
        return mask;
    });
    m.def("read_mask", [](const std::string& path, const Scene& scene) {
        return read_mask(path, scene.camera.width, scene.camera.height);
    });
    m.def("render",
          [](const Scene& scene_in, const MaterialHandle& material, int spp, int threads,
             std::optional<std::vector<double>> ambient) {
              Scene scene = scene_in;
              if (ambient) {
                  if (ambient->size() != 3 || (*ambient)[0] < 0 || (*ambient)[1] < 0 || (*ambient)[2] < 0)
                      throw InputError("ambient: expected three values >= 0 (R, G, B)");
                  scene.ambient = Rgb((*ambient)[0], (*ambient)[1], (*ambient)[2]);
              }
              RenderOptions options;
              options.samples_per_pixel = spp;
              if (const std::string err = options.validate(); !err.empty()) throw InputError(err);
              Image img;
              {
                  const py::gil_scoped_release release;
                  const ThreadLimit limit(threads);
                  const RayScene rays(scene);
                  img = render(scene, rays, material.value, options);
              }
              return to_array(img);
          },
          py::arg("scene"), py::arg("material"), py::arg("spp") = 1, py::arg("threads") = 0,
          py::arg("ambient") = std::nullopt);
    m.def("fit",
          [](const py::list& views, const py::dict& options, std::optional<MaterialHandle> truth,
             const py::object& callback) {
              std::vector<PyView> vs;
              for (const py::handle& v : views) {
                  const py::tuple t = v.cast<py::tuple>();
                  PyView pv{t[0].cast<std::shared_ptr<Scene>>(), t[1].cast<std::shared_ptr<Target>>(), {}, {}};
                  if (!t[2].is_none()) pv.mask = t[2].cast<std::vector<std::uint8_t>>();
                  if (!t[3].is_none()) pv.keep_clipped = t[3].cast<bool>();
                  vs.push_back(std::move(pv));
              }
              return run_fit(vs, options, std::move(truth), callback);
          },
          py::arg("views"), py::arg("options"), py::arg("truth") = std::nullopt, py::arg("callback") = py::none());
    m.def("presets", [] {
        py::list out;
        for (const auto& p : jensen2001_presets())
            out.append(py::dict(py::arg("name") = p.name,
                                py::arg("sigma_s_prime") = std::vector<double>{p.sigma_s_prime.r, p.sigma_s_prime.g,
                                                                               p.sigma_s_prime.b},
                                py::arg("sigma_a") = std::vector<double>{p.sigma_a.r, p.sigma_a.g, p.sigma_a.b}));
        return out;
    });
    m.def("export_material",
          [](const MaterialHandle& material, const std::string& format, const std::string& outdir,
             std::shared_ptr<Scene> scene, int samples, bool force) {
              const auto f = exporting::parse_format(format);
              if (!f) throw InputError("to: " + exporting::unknown_format_message(format));
              exporting::ExportOptions options;
              options.samples = samples;
              options.overwrite = force;
              const exporting::ExportResult r = exporting::export_material(material.value, *f, scene.get(), outdir, options);
              return py::dict(py::arg("files") = r.files, py::arg("warnings") = r.warnings);
          },
          py::arg("material"), py::arg("to"), py::arg("outdir"), py::arg("scene") = nullptr, py::arg("samples") = 256,
          py::arg("force") = false);
}
