// libFuzzer target: see fuzz/targets.h (matfit::fuzz::scene).
#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    matfit::fuzz::scene(data, size);
    return 0;
}
