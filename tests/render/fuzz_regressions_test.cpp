// Every input that once crashed a fuzz target (fuzz/regressions/TARGET/), replayed through the
// same code in the ordinary build: it must end in a result or an InputError.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "../../fuzz/targets.h"

namespace matfit {

TEST(FuzzRegressions, EveryInputThatOnceCrashedIsHandled) {
    const std::filesystem::path root = std::filesystem::path(MATFIT_SOURCE_DIR) / "fuzz" / "regressions";
    const std::pair<const char*, void (*)(const std::uint8_t*, std::size_t)> targets[] = {
        {"scene", fuzz::scene}, {"material", fuzz::material}, {"image", fuzz::image}, {"mesh", fuzz::mesh}};
    std::size_t replayed = 0;
    for (const auto& [name, run] : targets) {
        if (!std::filesystem::is_directory(root / name)) continue;
        for (const auto& f : std::filesystem::directory_iterator(root / name)) {
            std::ifstream in(f.path(), std::ios::binary);
            const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            SCOPED_TRACE(f.path().string());
            EXPECT_NO_THROW(run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
            ++replayed;
        }
    }
    // Also the seed corpus: the well-formed inputs go through the same code.
    for (const auto& [name, run] : targets)
        for (const auto& f : std::filesystem::directory_iterator(root.parent_path() / "corpus" / name)) {
            std::ifstream in(f.path(), std::ios::binary);
            const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            SCOPED_TRACE(f.path().string());
            EXPECT_NO_THROW(run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
            ++replayed;
        }
    EXPECT_GT(replayed, 10u);
}

}  // namespace matfit
