# libFuzzer targets (clang): cmake -DMATFIT_FUZZ=ON with CC=clang CXX=clang++; scripts/fuzz.sh.
foreach(target scene material image mesh)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE matfit::render)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
