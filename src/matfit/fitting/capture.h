// A capture file (issue 17): the views of one material, each a scene (camera, lights) and a
// photograph, with per-view settings; `matfit fit --capture FILE` fits them together and
// `matfit import-diligent --image 019,052,091 -o FILE` writes one (docs/cli.md):
//   {"views": [{"scene": "scene_019.json", "target": "019.png", "target_encoding": "linear",
//               "mask": "mask.png", "keep_clipped": false}, ...]}
// Relative paths are relative to the capture file's folder.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace matfit::fitting {

struct CaptureView {
    std::string scene, target;
    std::string target_encoding;      // "", "srgb" or "linear" (integer targets)
    std::string mask;                 // "" or an image: nonzero pixels are in the objective
    std::optional<bool> keep_clipped;  // else the command line's --keep-clipped
};

struct Capture {
    std::string file;
    std::vector<CaptureView> views;
};

// Reads and checks a capture file (unknown fields, a missing scene or target, an empty view list,
// a bad encoding: InputError naming the file and field). Paths come back resolved.
Capture read_capture(const std::string& path);
// Writes one (paths as given), atomically.
void write_capture(const std::string& path, const Capture& capture);

}  // namespace matfit::fitting
