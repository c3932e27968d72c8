// Atomic file output: write to a temporary file in the same folder, then rename over the target,
// so an interrupted or failed write never leaves a half-written file behind.
#pragma once

#include <string>

namespace matfit {

// Temporary name beside `path` (same folder, so the rename is atomic).
std::string temp_path_for(const std::string& path);
// Renames `tmp` over `path`; on failure removes `tmp` and throws InputError naming `path`.
void commit_temp_file(const std::string& tmp, const std::string& path);
void write_text_atomic(const std::string& path, const std::string& text);
// A number as every CSV matfit writes it (history, trace, study): %.6g.
std::string csv_number(double v);

// Whether `path` names something that exists; never throws (a name too long or unreadable counts
// as missing: std::filesystem::exists would throw, found by fuzz_material).
bool file_exists(const std::string& path);
bool is_folder(const std::string& path);
// The extension of `path` with its dot, in lower case (".exr" for "a/b.EXR"; "" when none).
std::string lower_extension(const std::string& path);

}  // namespace matfit
