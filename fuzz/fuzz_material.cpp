// libFuzzer target: see fuzz/targets.h (matfit::fuzz::material).
#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    matfit::fuzz::material(data, size);
    return 0;
}
