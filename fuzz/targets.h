// What each libFuzzer target does with one input, shared with the test that replays the inputs
// that once crashed (tests/render/fuzz_regressions_test.cpp). Every input must end in a result or
// an InputError; anything else (a crash, a sanitizer report, another exception, a broken promise
// below) is a bug.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/mesh_io.h"
#include "matfit/scene/scene_io.h"

namespace matfit::fuzz {

// The scene parser on JSON text. Mesh and normal-map files resolve against a folder that holds
// none: the parser's own checks are fuzzed here, the loaders below.
inline void scene(const std::uint8_t* data, std::size_t size) {
    try {
        parse_scene(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json", "/nonexistent");
    } catch (const InputError&) {}
}

// The material parser (inline JSON, presets, components).
inline void material(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    // Inline JSON only: anything else is read as a file name, which would fuzz the file system
    // around the process (different on every machine: scripts/fuzz.sh ci wants the same inputs).
    const auto first = text.find_first_not_of(" \t\r\n");
    if (first == std::string::npos || text[first] != '{') return;
    try {
        load_material(text);
    } catch (const InputError&) {}
}

// Writes the input after its first byte to a temporary file whose extension the first byte picks.
inline std::string as_file(const std::uint8_t* data, std::size_t size, const char* const* ext, int n_ext,
                           const char* tag) {
    // The process id at a fixed width: the path's length and form do not change from run to run,
    // so neither does the code it takes (libFuzzer's coverage, hence which inputs it keeps and
    // mutates: scripts/fuzz.sh ci relies on the same inputs on every machine).
    char pid[16];
    std::snprintf(pid, sizeof pid, "%010d", static_cast<int>(getpid()));
    const std::string path = "/tmp/matfit_fuzz_" + std::string(tag) + "_" + pid + ext[data[0] % n_ext];
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    return path;
}

// The image loaders: PNG (libpng / stb), JPEG and HDR (stb), EXR (OpenEXR), PFM (matfit).
inline void image(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return;
    static const char* const kExt[] = {".png", ".exr", ".pfm", ".hdr", ".jpg"};
    const std::string path = as_file(data, size, kExt, 5, "image");
    try {
        const Image img = read_image(path);
        if (img.pixels.size() != img.size() * 3) __builtin_trap();  // the loader's promise
    } catch (const InputError&) {}
    std::remove(path.c_str());
}

// The mesh loader (Assimp, then matfit's checks).
inline void mesh(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return;
    static const char* const kExt[] = {".ply", ".obj", ".stl", ".off"};
    const std::string path = as_file(data, size, kExt, 4, "mesh");
    try {
        const TriangleMesh m = load_mesh(path, {}, 1'000'000);
        for (std::uint32_t i : m.indices)
            if (i >= m.positions.size()) __builtin_trap();  // every index names a vertex
        if (m.normals.size() != m.positions.size()) __builtin_trap();
    } catch (const InputError&) {}
    std::remove(path.c_str());
}

}  // namespace matfit::fuzz
