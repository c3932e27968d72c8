#include "matfit/fitting/capture.h"

#include <filesystem>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/json_reader.h"

namespace matfit::fitting {

Capture read_capture(const std::string& path) {
    const Json json = parse_json_file(path);  // outlives the readers, which point into it
    JsonObject root(json, path, "");
    const std::filesystem::path base = std::filesystem::path(path).parent_path();
    auto resolve = [&](const std::string& f) {
        return std::filesystem::path(f).is_relative() ? (base / f).lexically_normal().string() : f;
    };
    Capture c;
    c.file = path;
    for (JsonObject& v : root.object_list("views")) {
        CaptureView view;
        view.scene = resolve(v.string("scene"));
        view.target = resolve(v.string("target"));
        view.target_encoding = v.string("target_encoding", "");
        if (!view.target_encoding.empty() && view.target_encoding != "srgb" && view.target_encoding != "linear")
            v.fail("target_encoding", "expected 'srgb' or 'linear', found '" + view.target_encoding + "'");
        if (v.has("mask")) view.mask = resolve(v.string("mask"));
        if (v.has("keep_clipped")) view.keep_clipped = v.boolean("keep_clipped");
        v.finish();
        c.views.push_back(view);
    }
    if (c.views.empty()) root.fail("views", "expected at least one view");
    root.finish();
    return c;
}

void write_capture(const std::string& path, const Capture& capture) {
    Json views = Json::array();
    for (const CaptureView& v : capture.views) {
        Json j{{"scene", v.scene}, {"target", v.target}};
        if (!v.target_encoding.empty()) j["target_encoding"] = v.target_encoding;
        if (!v.mask.empty()) j["mask"] = v.mask;
        if (v.keep_clipped) j["keep_clipped"] = *v.keep_clipped;
        views.push_back(j);
    }
    write_text_atomic(path, Json{{"views", views}}.dump(2) + "\n");
}

}  // namespace matfit::fitting
