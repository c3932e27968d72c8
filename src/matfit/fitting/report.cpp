#include "matfit/fitting/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "matfit/fit/objective.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace matfit::fitting {

namespace fs = std::filesystem;

namespace {

std::string esc(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}
std::string num(double v) { return fmt("%.6g", v); }

// A JSON value as a table cell: numbers to 6 digits, strings as they are.
std::string cell(const Json& j) {
    if (j.is_number()) return num(j.get<double>());
    if (j.is_string()) return esc(j.get<std::string>());
    if (j.is_boolean()) return j.get<bool>() ? "yes" : "no";
    if (j.is_null()) return "";
    return esc(j.dump());
}

struct Csv {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    int column(const std::string& name) const {
        const auto it = std::find(header.begin(), header.end(), name);
        return it == header.end() ? -1 : static_cast<int>(it - header.begin());
    }
};

Csv read_csv(const fs::path& path) {
    Csv csv;
    std::ifstream in(path);
    if (!in) throw InputError(path.string() + ": not found");
    std::string line;
    auto split = [](const std::string& l) {
        std::vector<std::string> out;
        std::stringstream ss(l);
        for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
        return out;
    };
    if (std::getline(in, line)) csv.header = split(line);
    while (std::getline(in, line))
        if (!line.empty()) csv.rows.push_back(split(line));
    return csv;
}

// The page around a body: one file, no scripts, readable from a phone to a wide screen.
std::string page(const std::string& title, const std::string& body) {
    return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
           "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
           esc(title) +
           "</title>\n<style>\n"
           "body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0;padding:1rem;color:#222;"
           "background:#fafafa;line-height:1.4}\n"
           "main{max-width:72rem;margin:0 auto}\nh1{font-size:1.5rem}h2{font-size:1.2rem;margin-top:2rem}\n"
           ".views{display:flex;flex-wrap:wrap;gap:1rem}\n.view{background:#fff;padding:.5rem;border:1px solid #ddd;"
           "border-radius:4px;flex:1 1 20rem;max-width:100%}\n"
           ".images{display:flex;flex-wrap:wrap;gap:.5rem}\nfigure{margin:0;flex:1 1 9rem;min-width:0}\n"
           "figure img{width:100%;height:auto;image-rendering:pixelated;background:#000}\n"
           "figcaption{font-size:.85rem;color:#555}\n"
           ".scale{height:.8rem;background:linear-gradient(to right,#2166ac,#f7f7f7,#b2182b);border:1px solid #999}\n"
           ".scale-labels{display:flex;justify-content:space-between;font-size:.75rem}\n"
           ".table{overflow-x:auto}\ntable{border-collapse:collapse;font-size:.9rem;background:#fff}\n"
           "th,td{border:1px solid #ddd;padding:.25rem .5rem;text-align:right;white-space:nowrap}\n"
           "th:first-child,td:first-child{text-align:left}\n.wide{color:#b2182b;font-weight:600}\n"
           "svg{width:100%;max-width:40rem;height:auto;background:#fff;border:1px solid #ddd}\n"
           ".panels{display:flex;flex-wrap:wrap;gap:1rem}.panels svg{flex:1 1 18rem;max-width:28rem}\n"
           "dl{display:grid;grid-template-columns:max-content 1fr;gap:.2rem 1rem;font-size:.9rem}dt{color:#555}dd{margin:0}\n"
           "</style>\n</head>\n<body>\n<main>\n" +
           body + "</main>\n</body>\n</html>\n";
}

// A line chart as inline SVG: y on a log10 scale if `log_y`, ticks at each decade.
std::string svg_chart(const std::vector<double>& xs, const std::vector<double>& ys, const std::string& x_label,
                      const std::string& y_label, bool log_y, bool steps, const std::vector<double>& y_err = {}) {
    const double w = 640, h = 300, left = 70, right = 15, top = 15, bottom = 45;
    std::vector<double> ty;
    for (double y : ys) ty.push_back(log_y ? std::log10(std::max(y, 1e-300)) : y);
    double x0 = *std::min_element(xs.begin(), xs.end()), x1 = *std::max_element(xs.begin(), xs.end());
    double y0 = *std::min_element(ty.begin(), ty.end()), y1 = *std::max_element(ty.begin(), ty.end());
    for (std::size_t i = 0; i < y_err.size(); ++i) {
        y0 = std::min(y0, ty[i] - y_err[i]);
        y1 = std::max(y1, ty[i] + y_err[i]);
    }
    if (log_y) {
        y0 = std::floor(y0);
        y1 = std::ceil(y1);
    }
    if (!log_y) y0 = std::min(0.0, y0);
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y1 = y0 + 1;
    auto X = [&](double x) { return left + (x - x0) / (x1 - x0) * (w - left - right); };
    auto Y = [&](double y) { return top + (y1 - y) / (y1 - y0) * (h - top - bottom); };
    std::ostringstream o;
    o << "<svg viewBox=\"0 0 " << w << " " << h << "\" role=\"img\" aria-label=\"" << esc(y_label) << "\">\n";
    o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << w - left - right << "\" height=\""
      << h - top - bottom << "\" fill=\"none\" stroke=\"#999\"/>\n";
    // y ticks: decades (log) or five steps.
    const int n = log_y ? static_cast<int>(y1 - y0) : 5;
    for (int i = 0; i <= n; ++i) {
        const double v = y0 + (y1 - y0) * i / n;
        o << "<line x1=\"" << left - 4 << "\" x2=\"" << left << "\" y1=\"" << Y(v) << "\" y2=\"" << Y(v)
          << "\" stroke=\"#999\"/><text x=\"" << left - 6 << "\" y=\"" << Y(v) + 4
          << "\" font-size=\"11\" text-anchor=\"end\">" << (log_y ? "1e" + fmt("%.0f", v) : num(v)) << "</text>\n";
    }
    for (int i = 0; i <= 4; ++i) {
        const double v = x0 + (x1 - x0) * i / 4;
        o << "<text x=\"" << X(v) << "\" y=\"" << h - bottom + 15 << "\" font-size=\"11\" text-anchor=\"middle\">"
          << (x1 - x0 > 20 ? num(std::round(v)) : num(std::round(v * 100) / 100)) << "</text>\n";
    }
    o << "<text x=\"" << (left + w - right) / 2 << "\" y=\"" << h - 8 << "\" font-size=\"12\" text-anchor=\"middle\">"
      << esc(x_label) << "</text>\n<text x=\"14\" y=\"" << (top + h - bottom) / 2
      << "\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 " << (top + h - bottom) / 2 << ")\">"
      << esc(y_label) << "</text>\n<polyline fill=\"none\" stroke=\"#2166ac\" stroke-width=\"2\" points=\"";
    for (std::size_t i = 0; i < xs.size(); ++i) {
        if (steps && i > 0) o << X(xs[i]) << "," << Y(ty[i - 1]) << " ";
        o << X(xs[i]) << "," << Y(ty[i]) << " ";
    }
    o << "\"/>\n";
    for (std::size_t i = 0; i < y_err.size(); ++i)
        o << "<line x1=\"" << X(xs[i]) << "\" x2=\"" << X(xs[i]) << "\" y1=\"" << Y(ty[i] - y_err[i]) << "\" y2=\""
          << Y(ty[i] + y_err[i]) << "\" stroke=\"#2166ac\"/><circle cx=\"" << X(xs[i]) << "\" cy=\"" << Y(ty[i])
          << "\" r=\"3\" fill=\"#2166ac\"/>\n";
    o << "</svg>\n";
    return o.str();
}

// The diverging colour of a signed difference d in [-1, 1] (blue, white, red), as linear RGB
// for write_image's sRGB encoding.
Rgb diverging(double d) {
    d = std::clamp(d, -1.0, 1.0);
    const EncodedRgb white{0.97, 0.97, 0.97}, red{0.70, 0.09, 0.17}, blue{0.13, 0.40, 0.67};
    const EncodedRgb& end = d >= 0 ? red : blue;
    const double t = std::abs(d);
    return srgb_decode(EncodedRgb{white.r + t * (end.r - white.r), white.g + t * (end.g - white.g),
                                  white.b + t * (end.b - white.b)});
}

std::string machine() {
    std::string model = "unknown CPU";
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

// One view's three images into OUTDIR/report/; returns its HTML.
std::string view_section(const fs::path& outdir, const Json& result, const Material& material, std::size_t v,
                         const std::string& scene_file, const std::string& target_file, const std::string& encoding,
                         double error) {
    Scene scene = load_scene(scene_file);
    const Json& params = result.at("parameters");
    const std::string exposure = v == 0 ? "exposure" : "exposure_" + std::to_string(v + 1);
    if (params.contains(exposure)) scene.exposure *= params[exposure].get<double>();
    if (params.contains("ambient_r"))
        scene.ambient = Rgb(params["ambient_r"].get<double>(), params["ambient_g"].get<double>(),
                            params["ambient_b"].get<double>());
    const Target target = load_target(target_file, scene.camera, encoding);
    ParameterSpace space = ParameterSpace::for_material(material);
    space.fix_all(material);
    RenderOptions options;
    options.samples_per_pixel = result.value("samples_per_pixel", 1);
    space.configure(options);
    const RayScene rays(scene);
    const std::vector<std::uint32_t> visible = visible_pixels(scene, rays);
    const ShadingCache cache(scene, rays, visible, material, options);
    const Image fitted = cache.image(material);
    const Image shown = target.linear_image();
    // The signed difference of the display values (the objective's space), channel mean.
    std::vector<double> d(fitted.size(), 0);
    std::vector<double> magnitudes;
    for (std::uint32_t p : visible) {
        const EncodedRgb a = encode_for_comparison(fitted.at(p), target.ldr),
                         b = encode_for_comparison(shown.at(p), target.ldr);
        d[p] = ((a.r - b.r) + (a.g - b.g) + (a.b - b.b)) / 3;
        magnitudes.push_back(std::abs(d[p]));
    }
    double scale = 1.0 / 255;
    if (!magnitudes.empty()) {
        std::nth_element(magnitudes.begin(), magnitudes.begin() + magnitudes.size() * 99 / 100, magnitudes.end());
        scale = std::max(scale, magnitudes[magnitudes.size() * 99 / 100]);
    }
    // Round the scale up to 1, 2 or 5 times a power of ten.
    const double decade = std::pow(10, std::floor(std::log10(scale)));
    scale = decade * (scale <= decade ? 1 : scale <= 2 * decade ? 2 : scale <= 5 * decade ? 5 : 10);
    Image diff(fitted.width, fitted.height);
    for (std::size_t p = 0; p < diff.size(); ++p) diff.set(p, Rgb(0.02, 0.02, 0.02));
    for (std::uint32_t p : visible) diff.set(p, diverging(d[p] / scale));
    const std::string stem = "report/view_" + std::to_string(v + 1);
    write_image((outdir / (stem + "_target.png")).string(), shown);
    write_image((outdir / (stem + "_fit.png")).string(), fitted);
    write_image((outdir / (stem + "_difference.png")).string(), diff);
    std::ostringstream o;
    o << "<div class=\"view\"><h3>View " << v + 1 << "</h3>\n<p>" << esc(scene_file) << " &middot; "
      << esc(target_file) << " &middot; error " << num(error) << "</p>\n<div class=\"images\">\n"
      << "<figure><img src=\"" << stem << "_target.png\" alt=\"target, view " << v + 1
      << "\"><figcaption>target</figcaption></figure>\n"
      << "<figure><img src=\"" << stem << "_fit.png\" alt=\"fit, view " << v + 1
      << "\"><figcaption>fit</figcaption></figure>\n"
      << "<figure><img src=\"" << stem << "_difference.png\" alt=\"difference, view " << v + 1
      << "\"><figcaption>fit &minus; target (display values)</figcaption><div class=\"scale\"></div>"
      << "<div class=\"scale-labels\"><span>&minus;" << num(scale) << "</span><span>0</span><span>+" << num(scale)
      << "</span></div></figure>\n</div></div>\n";
    return o.str();
}

}  // namespace

std::string write_fit_report(const std::string& outdir_s) {
    const fs::path outdir(outdir_s);
    const fs::path result_path = outdir / "result.json";
    if (!file_exists(result_path.string()))
        throw InputError(outdir_s + ": holds no fit (no result.json) and no study (no summary.csv)");
    const Json result = parse_json_file(result_path.string());
    const Material material = parse_material(result.at("material"), result_path.string() + ": material");
    fs::create_directories(outdir / "report");

    std::ostringstream body;
    body << "<h1>matfit fit: " << esc(result.value("model", std::string("?"))) << "</h1>\n<p>"
         << esc(outdir_s) << " &middot; error " << num(result.at("final_error").get<double>()) << " &middot; "
         << result.at("evaluations").get<std::size_t>() << " evaluations &middot; "
         << fmt("%.2f", result.at("seconds").get<double>()) << " s</p>\n";

    // Views.
    body << "<h2>Target, fit and difference</h2>\n<div class=\"views\">\n";
    const std::string encoding = result.value("target_encoding", std::string());
    if (result.contains("views")) {
        std::size_t v = 0;
        for (const Json& view : result["views"]) {
            body << view_section(outdir, result, material, v, view.at("scene").get<std::string>(),
                                 view.at("target").get<std::string>(), encoding, view.at("error").get<double>());
            ++v;
        }
    } else {
        body << view_section(outdir, result, material, 0, result.at("scene").get<std::string>(),
                             result.at("target").get<std::string>(), encoding, result.at("final_error").get<double>());
    }
    body << "</div>\n";

    // Convergence.
    if (file_exists((outdir / "trace.csv").string())) {
        const Csv trace = read_csv(outdir / "trace.csv");
        const int ev = trace.column("evaluation"), err = trace.column("error");
        std::vector<double> xs, ys;
        for (const auto& row : trace.rows) {
            xs.push_back(std::stod(row.at(ev)));
            ys.push_back(std::stod(row.at(err)));
        }
        if (!xs.empty()) {
            xs.push_back(result.at("evaluations").get<double>());
            ys.push_back(ys.back());
            body << "<h2>Convergence</h2>\n"
                 << svg_chart(xs, ys, "evaluations", "best error (log scale)", true, true);
        }
    }

    // Parameters.
    const Json& params = result.at("parameters");
    const Json truth = result.value("truth", Json());
    const Json percent = result.value("percent_error", Json());
    const Json sigma = result.contains("uncertainty") ? result["uncertainty"].value("parameters", Json()) : Json();
    const Json intervals = result.contains("interval") ? result["interval"].value("parameters", Json()) : Json();
    std::vector<std::string> wide;
    if (result.contains("interval")) wide = result["interval"].value("wide", std::vector<std::string>{});
    body << "<h2>Parameters</h2>\n<div class=\"table\"><table>\n<tr><th>parameter</th><th>fit</th>";
    if (!truth.is_null()) body << "<th>truth</th><th>error %</th>";
    body << "<th>&sigma; (noise only)</th><th>interval low</th><th>interval high</th></tr>\n";
    for (auto it = params.begin(); it != params.end(); ++it) {
        const bool is_wide = std::find(wide.begin(), wide.end(), it.key()) != wide.end();
        body << "<tr><td" << (is_wide ? " class=\"wide\"" : "") << ">" << esc(it.key()) << "</td><td>"
             << cell(it.value()) << "</td>";
        if (!truth.is_null())
            body << "<td>" << (truth.contains(it.key()) ? cell(truth[it.key()]) : "") << "</td><td>"
                 << (percent.is_object() && percent.contains(it.key()) ? fmt("%.3f", percent[it.key()].get<double>())
                                                                        : "")
                 << "</td>";
        const Json s = sigma.is_object() && sigma.contains(it.key()) ? sigma[it.key()] : Json();
        body << "<td>" << (s.is_object() && s.contains("sigma") ? cell(s["sigma"]) : "") << "</td>";
        const Json in = intervals.is_object() && intervals.contains(it.key()) ? intervals[it.key()] : Json();
        body << "<td>" << (in.is_object() ? cell(in.value("low", Json())) : "") << "</td><td>"
             << (in.is_object() ? cell(in.value("high", Json())) : "") << "</td></tr>\n";
    }
    body << "</table></div>\n";
    if (!wide.empty()) {
        body << "<p>The data barely constrain (interval wider than 10% of the value): <span class=\"wide\">";
        for (std::size_t i = 0; i < wide.size(); ++i) body << (i ? ", " : "") << esc(wide[i]);
        body << "</span>.</p>\n";
    }
    if (result.contains("unused") && !result["unused"].empty()) {
        body << "<p>Not used by this model's settings: ";
        for (std::size_t i = 0; i < result["unused"].size(); ++i)
            body << (i ? ", " : "") << cell(result["unused"][i].is_object() ? result["unused"][i].value("name", Json())
                                                                          : result["unused"][i]);
        body << ".</p>\n";
    }

    // Settings, timings, machine.
    const Json& opt = result.at("optimizer");
    body << "<h2>Settings</h2>\n<dl>\n";
    auto item = [&](const std::string& k, const std::string& v) { body << "<dt>" << esc(k) << "</dt><dd>" << v << "</dd>\n"; };
    item("optimizer", cell(opt.value("method", Json())) + " (asked: " + cell(opt.value("requested", Json())) + ")");
    item("seed", cell(opt.value("seed", Json())));
    item("GA", "population " + cell(opt.value("population", Json())) + ", generations " +
                   cell(opt.value("generations", Json())));
    item("budget", cell(opt.value("max_evaluations", Json())) + " evaluations");
    item("stop", cell(result.value("stop_reason", Json())));
    item("pixels", cell(result.value("pixels", Json())) + " (" + cell(result.value("clipped_pixels", Json())) +
                       " clipped left out), " + cell(result.value("samples_per_pixel", Json())) + " spp");
    item("time", fmt("%.3f", result.at("seconds").get<double>()) + " s (set-up " +
                     fmt("%.3f", result.value("setup_seconds", 0.0)) + " s)" +
                     (result.contains("interval")
                          ? ", intervals " + fmt("%.3f", result["interval"].value("seconds", 0.0)) + " s"
                          : ""));
    item("threads", cell(result.value("threads", Json())));
    item("machine", esc(machine()));
    body << "</dl>\n";
    const std::string path = (outdir / "report.html").string();
    write_text_atomic(path, page("matfit fit " + outdir_s, body.str()));
    return path;
}

std::string write_study_report(const std::string& outdir_s) {
    const fs::path outdir(outdir_s);
    const Csv summary = read_csv(outdir / "summary.csv");
    const int sweep = summary.column("sweep"), value = summary.column("value"),
              mean = summary.column("mean_percent_error"), sd = summary.column("mean_percent_error_sd");
    if (sweep < 0 || value < 0 || mean < 0) throw InputError((outdir / "summary.csv").string() + ": not a study's summary");
    std::map<std::string, std::vector<const std::vector<std::string>*>> by_sweep;
    std::vector<std::string> order;
    for (const auto& row : summary.rows) {
        if (!by_sweep.count(row.at(sweep))) order.push_back(row.at(sweep));
        by_sweep[row.at(sweep)].push_back(&row);
    }
    std::ostringstream body;
    body << "<h1>matfit study</h1>\n<p>" << esc(outdir_s) << " &middot; " << summary.rows.size()
         << " settings</p>\n<h2>Figure 1: mean percent error of the parameters</h2>\n<div class=\"panels\">\n";
    for (const std::string& name : order) {
        std::vector<double> xs, ys, es;
        for (const auto* row : by_sweep[name]) {
            xs.push_back(std::stod(row->at(value)));
            ys.push_back(std::stod(row->at(mean)));
            es.push_back(sd >= 0 ? std::stod(row->at(sd)) : 0.0);
        }
        body << svg_chart(xs, ys, name, "mean percent error", false, false, es);
    }
    body << "</div>\n<h2>Summary</h2>\n<div class=\"table\"><table>\n<tr>";
    for (const auto& h : summary.header) body << "<th>" << esc(h) << "</th>";
    body << "</tr>\n";
    for (const auto& row : summary.rows) {
        body << "<tr>";
        for (const auto& c : row) body << "<td>" << esc(c) << "</td>";
        body << "</tr>\n";
    }
    body << "</table></div>\n<h2>Machine</h2>\n<p>" << esc(machine()) << "</p>\n";
    const std::string path = (outdir / "report.html").string();
    write_text_atomic(path, page("matfit study " + outdir_s, body.str()));
    return path;
}

std::string write_report(const std::string& outdir) {
    if (file_exists((fs::path(outdir) / "result.json").string())) return write_fit_report(outdir);
    if (file_exists((fs::path(outdir) / "summary.csv").string())) return write_study_report(outdir);
    throw InputError(outdir + ": holds no fit (no result.json) and no study (no summary.csv)");
}

}  // namespace matfit::fitting
