// libFuzzer target: see fuzz/targets.h (matfit::fuzz::mesh).
#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    matfit::fuzz::mesh(data, size);
    return 0;
}
