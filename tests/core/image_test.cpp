#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "test_util.h"

namespace matfit {

static Image gradient(int w, int h) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.set(x, y, Rgb(0.01 * x, 0.02 * y, 0.5 + 0.1 * (x + y) / (w + h)));
    return img;
}

TEST(ImageIo, ExrRoundTripIsExact) {
    const auto dir = testing::temp_dir();
    const Image img = gradient(7, 5);
    const std::string p = (dir / "a.exr").string();
    write_image(p, img);
    const Image back = read_image(p);
    ASSERT_EQ(back.width, 7);
    ASSERT_EQ(back.height, 5);
    EXPECT_EQ(back.pixels, img.pixels);
}

TEST(ImageIo, PfmRoundTripAndBottomToTopRows) {
    const auto dir = testing::temp_dir();
    Image img(2, 3);
    img.set(0, 0, Rgb(1, 2, 3));  // top-left
    img.set(1, 2, Rgb(7, 8, 9));  // bottom-right
    const std::string p = (dir / "a.pfm").string();
    write_image(p, img);
    EXPECT_EQ(read_image(p).pixels, img.pixels);
    // The file's first data row is the image's BOTTOM row: its second pixel is (7, 8, 9).
    std::ifstream in(p, std::ios::binary);
    std::string magic, scale;
    int w, h;
    in >> magic >> w >> h >> scale;
    in.get();
    float row[6];
    in.read(reinterpret_cast<char*>(row), sizeof row);
    EXPECT_EQ(magic, "PF");
    EXPECT_EQ(scale, "-1.0");
    EXPECT_FLOAT_EQ(row[3], 7);
    EXPECT_FLOAT_EQ(row[5], 9);
}

TEST(ImageIo, PngStoresSrgbCodesIn8And16Bits) {
    const auto dir = testing::temp_dir();
    Image img(3, 1);
    img.set(0, 0, Rgb(0.5, 0.0, 2.0));  // 2.0 is clamped to white
    img.set(1, 0, Rgb(0.214041140, 1.0, 0.0));
    for (int bits : {8, 16}) {
        const std::string p = (dir / ("a" + std::to_string(bits) + ".png")).string();
        write_image(p, img, bits);
        const Image back = read_image(p);                        // stored (encoded) values in [0, 1]
        const double q = bits == 8 ? 0.51 / 255 : 0.51 / 65535;  // half a code, plus float rounding
        EXPECT_NEAR(back.at(0, 0).r, srgb_encode(0.5), q);
        EXPECT_NEAR(back.at(0, 0).b, 1.0, 1e-9);
        EXPECT_NEAR(back.at(1, 0).r, 0.5, q);
        EXPECT_NEAR(back.at(1, 0).g, 1.0, 1e-9);
    }
}

TEST(ImageIo, ErrorsNameTheFile) {
    const auto dir = testing::temp_dir();
    auto msg = testing::message_of<InputError>([&] { read_image((dir / "missing.exr").string()); });
    EXPECT_NE(msg.find("missing.exr"), std::string::npos);
    EXPECT_NE(msg.find("not found"), std::string::npos);
    msg = testing::message_of<InputError>([&] { read_image(testing::write_file(dir / "bad.png", "not a png")); });
    EXPECT_NE(msg.find("bad.png"), std::string::npos);
    msg = testing::message_of<InputError>([&] { read_image(testing::write_file(dir / "bad.exr", "not an exr")); });
    EXPECT_NE(msg.find("bad.exr"), std::string::npos);
    msg = testing::message_of<InputError>([&] { read_image((dir / "x.tga").string()); });
    EXPECT_NE(msg.find("unsupported image type"), std::string::npos);
    msg = testing::message_of<InputError>(
        [&] { read_image(testing::write_file(dir / "short.pfm", "PF\n4 4\n-1.0\nabc")); });
    EXPECT_NE(msg.find("truncated"), std::string::npos);
}

TEST(ImageIo, FailedWriteLeavesNoFile) {
    const auto dir = testing::temp_dir();
    const auto p = dir / "no_such_folder" / "a.exr";
    EXPECT_THROW(write_image(p.string(), gradient(2, 2)), InputError);
    EXPECT_FALSE(std::filesystem::exists(p));
}

TEST(ImageIo, MaskIsThresholdedAndSizeChecked) {
    const auto dir = testing::temp_dir();
    Image m(2, 2);
    m.set(1, 0, Rgb(1, 1, 1));
    const std::string p = (dir / "m.png").string();
    write_image(p, m);
    const auto mask = read_mask(p, 2, 2);
    EXPECT_EQ(mask, (std::vector<std::uint8_t>{0, 1, 0, 0}));
    const auto msg = testing::message_of<InputError>([&] { read_mask(p, 3, 2); });
    EXPECT_NE(msg.find("expected 3x2"), std::string::npos);
}

}  // namespace matfit
