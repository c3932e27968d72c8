#include "matfit/core/image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <png.h>
#include <stb_image.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"

namespace matfit {
namespace {

Image read_exr(const std::string& path) {
    try {
        Imf::InputFile file(path.c_str());
        const Imath::Box2i dw = file.header().dataWindow();
        const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        if (w <= 0 || h <= 0) throw_input_error(path, "", "EXR has an empty data window");
        const Imf::ChannelList& channels = file.header().channels();
        const bool has_rgb = channels.findChannel("R") && channels.findChannel("G") && channels.findChannel("B");
        const bool has_y = channels.findChannel("Y") != nullptr;
        if (!has_rgb && !has_y) throw_input_error(path, "", "EXR has neither R, G, B nor Y channels");
        Image img(w, h);
        Imf::FrameBuffer fb;
        char* base = reinterpret_cast<char*>(img.pixels.data()) -
                     (static_cast<std::ptrdiff_t>(dw.min.x) + static_cast<std::ptrdiff_t>(dw.min.y) * w) * 3 *
                         static_cast<std::ptrdiff_t>(sizeof(float));
        const std::size_t xs = 3 * sizeof(float), ys = xs * w;
        if (has_rgb) {
            fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys));
            fb.insert("G", Imf::Slice(Imf::FLOAT, base + sizeof(float), xs, ys));
            fb.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), xs, ys));
        } else {
            fb.insert("Y", Imf::Slice(Imf::FLOAT, base, xs, ys));
        }
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
        if (!has_rgb)
            for (std::size_t i = 0; i < img.size(); ++i)
                img.pixels[3 * i + 1] = img.pixels[3 * i + 2] = img.pixels[3 * i];
        return img;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw_input_error(path, "", std::string("cannot read EXR: ") + e.what());
    }
}

void write_exr(const std::string& path, const Image& img) {
    const std::string tmp = temp_path_for(path);
    try {
        Imf::Header header(img.width, img.height);
        header.channels().insert("R", Imf::Channel(Imf::FLOAT));
        header.channels().insert("G", Imf::Channel(Imf::FLOAT));
        header.channels().insert("B", Imf::Channel(Imf::FLOAT));
        Imf::OutputFile file(tmp.c_str(), header);
        Imf::FrameBuffer fb;
        char* base = const_cast<char*>(reinterpret_cast<const char*>(img.pixels.data()));
        const std::size_t xs = 3 * sizeof(float), ys = xs * img.width;
        fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys));
        fb.insert("G", Imf::Slice(Imf::FLOAT, base + sizeof(float), xs, ys));
        fb.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), xs, ys));
        file.setFrameBuffer(fb);
        file.writePixels(img.height);
    } catch (const std::exception& e) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw_input_error(path, "", std::string("cannot write EXR: ") + e.what());
    }
    commit_temp_file(tmp, path);
}

// PFM (Portable Float Map): "PF\n W H\n scale\n" then float RGB rows from the BOTTOM row up;
// a negative scale means little-endian.
Image read_pfm(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw_input_error(path, "", "cannot open file");
    std::string magic;
    int w = 0, h = 0;
    double scale = 0;
    in >> magic >> w >> h >> scale;
    if (!in || (magic != "PF" && magic != "Pf"))
        throw_input_error(path, "header", "not a PFM file (expected 'PF' or 'Pf', width, height, scale)");
    if (w <= 0 || h <= 0 || w > 65536 || h > 65536 || scale == 0)
        throw_input_error(path, "header", "invalid size or scale in PFM header");
    in.get();  // the single whitespace after the scale
    const int channels = magic == "PF" ? 3 : 1;
    std::vector<float> raw(static_cast<std::size_t>(w) * h * channels);
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * sizeof(float)));
    if (!in) throw_input_error(path, "", "PFM file is truncated");
    const bool little = scale < 0;
    const std::uint16_t probe = 1;
    const bool host_little = *reinterpret_cast<const std::uint8_t*>(&probe) == 1;
    if (little != host_little)
        for (float& f : raw) {
            std::uint32_t u;
            std::memcpy(&u, &f, 4);
            u = __builtin_bswap32(u);
            std::memcpy(&f, &u, 4);
        }
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const std::size_t src =
                    (static_cast<std::size_t>(h - 1 - y) * w + x) * channels + (channels == 3 ? c : 0);
                img.pixels[(static_cast<std::size_t>(y) * w + x) * 3 + c] = raw[src];
            }
    return img;
}

void write_pfm(const std::string& path, const Image& img) {
    const std::string tmp = temp_path_for(path);
    {
        std::ofstream out(tmp, std::ios::binary);
        if (!out) throw_input_error(path, "", "cannot open file for writing");
        out << "PF\n" << img.width << " " << img.height << "\n-1.0\n";
        for (int y = img.height - 1; y >= 0; --y)
            out.write(reinterpret_cast<const char*>(&img.pixels[static_cast<std::size_t>(y) * img.width * 3]),
                      static_cast<std::streamsize>(img.width * 3 * sizeof(float)));
        if (!out) throw_input_error(path, "", "write failed");
    }
    commit_temp_file(tmp, path);
}

Image read_stb(const std::string& path, bool linear_hdr) {
    int w = 0, h = 0, n = 0;
    Image img;
    if (linear_hdr) {
        std::unique_ptr<float, void (*)(void*)> data(stbi_loadf(path.c_str(), &w, &h, &n, 3), stbi_image_free);
        if (!data) throw_input_error(path, "", std::string("cannot read image: ") + stbi_failure_reason());
        img = Image(w, h);
        std::copy(data.get(), data.get() + img.pixels.size(), img.pixels.begin());
        return img;
    }
    if (stbi_is_16_bit(path.c_str())) {
        std::unique_ptr<stbi_us, void (*)(void*)> data(stbi_load_16(path.c_str(), &w, &h, &n, 3), stbi_image_free);
        if (!data) throw_input_error(path, "", std::string("cannot read image: ") + stbi_failure_reason());
        img = Image(w, h);
        for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = data.get()[i] / 65535.0f;
        return img;
    }
    std::unique_ptr<stbi_uc, void (*)(void*)> data(stbi_load(path.c_str(), &w, &h, &n, 3), stbi_image_free);
    if (!data) throw_input_error(path, "", std::string("cannot read image: ") + stbi_failure_reason());
    img = Image(w, h);
    for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = data.get()[i] / 255.0f;
    return img;
}

void write_png(const std::string& path, const Image& img, int bits) {
    if (bits != 8 && bits != 16) throw_input_error(path, "", "PNG bit depth must be 8 or 16");
    const std::string tmp = temp_path_for(path);
    FILE* fp = std::fopen(tmp.c_str(), "wb");
    if (!fp) throw_input_error(path, "", "cannot open file for writing");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    const int bytes = bits / 8;
    std::vector<unsigned char> row(static_cast<std::size_t>(img.width) * 3 * bytes);
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(fp);
        std::remove(tmp.c_str());
        throw_input_error(path, "", "PNG encoding failed");
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, img.width, img.height, bits, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    const double maxv = bits == 8 ? 255.0 : 65535.0;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const double lin = img.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3 + c];
                const double e = std::clamp(srgb_encode(lin), 0.0, 1.0);
                const unsigned v = static_cast<unsigned>(std::lround(e * maxv));
                const std::size_t o = (static_cast<std::size_t>(x) * 3 + c) * bytes;
                if (bits == 8) {
                    row[o] = static_cast<unsigned char>(v);
                } else {
                    row[o] = static_cast<unsigned char>(v >> 8);  // PNG stores 16-bit samples big-endian
                    row[o + 1] = static_cast<unsigned char>(v & 0xff);
                }
            }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(fp) != 0) {
        std::remove(tmp.c_str());
        throw_input_error(path, "", "write failed");
    }
    commit_temp_file(tmp, path);
}

}  // namespace

ImageFormat image_format_from_path(const std::string& path) {
    const std::string ext = lower_extension(path);
    if (ext == ".exr") return ImageFormat::exr;
    if (ext == ".pfm") return ImageFormat::pfm;
    if (ext == ".png") return ImageFormat::png;
    if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::jpeg;
    if (ext == ".hdr") return ImageFormat::hdr;
    throw_input_error(path, "", "unsupported image type '" + ext + "' (expected .exr, .pfm, .png, .jpg, .hdr)");
}

bool is_linear_format(ImageFormat f) { return f == ImageFormat::exr || f == ImageFormat::pfm || f == ImageFormat::hdr; }

Image read_image(const std::string& path) {
    const ImageFormat f = image_format_from_path(path);
    if (!file_exists(path)) throw_input_error(path, "", "file not found");
    switch (f) {
        case ImageFormat::exr:
            return read_exr(path);
        case ImageFormat::pfm:
            return read_pfm(path);
        case ImageFormat::hdr:
            return read_stb(path, true);
        default:
            return read_stb(path, false);
    }
}

void write_image(const std::string& path, const Image& img, int png_bits) {
    switch (image_format_from_path(path)) {
        case ImageFormat::exr:
            write_exr(path, img);
            return;
        case ImageFormat::pfm:
            write_pfm(path, img);
            return;
        case ImageFormat::png:
            write_png(path, img, png_bits);
            return;
        default:
            throw_input_error(path, "", "can only write .exr, .pfm or .png");
    }
}

std::vector<std::uint8_t> read_mask(const std::string& path, int expected_width, int expected_height) {
    const Image img = read_image(path);
    if (img.width != expected_width || img.height != expected_height) {
        std::ostringstream os;
        os << "mask is " << img.width << "x" << img.height << ", expected " << expected_width << "x" << expected_height
           << " (the camera's size)";
        throw_input_error(path, "", os.str());
    }
    float maxv = 0;
    for (float v : img.pixels) maxv = std::max(maxv, v);
    std::vector<std::uint8_t> mask(img.size());
    for (std::size_t i = 0; i < img.size(); ++i) {
        const Rgb c = img.at(i);
        mask[i] = std::max({c.r, c.g, c.b}) > 0.5 * maxv && maxv > 0;
    }
    return mask;
}

}  // namespace matfit
