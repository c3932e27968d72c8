// Helpers shared by the tests: temporary folders and files.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "matfit/scene/scene.h"

namespace matfit::testing {

// A fresh folder under the system temp dir, named after the running test.
inline std::filesystem::path temp_dir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    auto dir = std::filesystem::temp_directory_path() / "matfit_tests" /
               (std::string(info->test_suite_name()) + "." + info->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline std::string write_file(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
}

// Runs a function expected to throw E; returns the message.
template <typename E, typename F>
std::string message_of(F&& f) {
    try {
        f();
    } catch (const E& e) {
        return e.what();
    }
    ADD_FAILURE() << "expected an exception";
    return "";
}

// A readable, unique name for a parameterised test's case: its index, then `text` in lower case
// with every run of characters other than letters and digits made one '_', cut to 48 characters.
inline std::string case_name(std::size_t index, const std::string& text) {
    std::string out = std::to_string(index) + "_";
    bool gap = false;
    for (char c : text) {
        if (out.size() >= 48) break;
        const bool word = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
        if (word) {
            if (gap && out.back() != '_') out += '_';
            out += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
        }
        gap = !word;
    }
    return out;
}

// A sphere 20 mm across (unit_mm 10) under two point lights, seen from 4 units: small enough for
// the translucent model's set-up; the fitting tests' scene.
inline Scene two_light_sphere(int size = 40) {
    Scene s;
    s.camera.eye = {0, 0, 4};
    s.camera.look_at = {0, 0, 0};
    s.camera.fov_y_deg = 35;
    s.camera.width = s.camera.height = size;
    s.shapes.push_back(Sphere{{0, 0, 0}, 1});
    s.lights.push_back(PointLight{{3, 3, 4}, Rgb(14, 14, 14)});
    s.lights.push_back(PointLight{{-4, 1, 2}, Rgb(6, 6, 6)});
    s.unit_mm = 10;
    return s;
}

}  // namespace matfit::testing
