#include "matfit/core/file_util.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "matfit/core/error.h"

namespace matfit {

std::string temp_path_for(const std::string& path) { return path + ".tmp" + std::to_string(::getpid()); }

void commit_temp_file(const std::string& tmp, const std::string& path) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw_input_error(path, "", "cannot write file: " + ec.message());
    }
}

void write_text_atomic(const std::string& path, const std::string& text) {
    const std::string tmp = temp_path_for(path);
    {
        std::ofstream out(tmp, std::ios::binary);
        if (!out) throw_input_error(path, "", "cannot open file for writing");
        out << text;
        out.flush();
        if (!out) {
            std::error_code ec;
            std::filesystem::remove(tmp, ec);
            throw_input_error(path, "", "write failed");
        }
    }
    commit_temp_file(tmp, path);
}

bool file_exists(const std::string& path) {
    std::error_code ec;
    return std::filesystem::exists(path, ec) && !ec;
}

bool is_folder(const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec) && !ec;
}

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext;
}

std::string csv_number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

}  // namespace matfit
