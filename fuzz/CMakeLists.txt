# libFuzzer targets (docs/fuzzing.md): one per input the program reads. Each is
# fuzz/<name>_fuzz.cpp → build-fuzz/fuzz/keypose_fuzz_<name>; `scripts/fuzz` builds and runs them.
# KEYPOSE_FUZZ=ON (top-level CMakeLists.txt) has instrumented every target of the build already.
set(KEYPOSE_FUZZ_TARGETS c3d bvh amc trc csv dance_folder study study_create server audio weights
    beat_annotations manifest batch_record study_db animation)
add_custom_target(keypose_fuzz)
foreach(name IN LISTS KEYPOSE_FUZZ_TARGETS)
  add_executable(keypose_fuzz_${name} ${name}_fuzz.cpp)
  target_include_directories(keypose_fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(keypose_fuzz_${name} PRIVATE keypose keypose_warnings)
  target_link_options(keypose_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(keypose_fuzz keypose_fuzz_${name})
endforeach()
target_link_libraries(keypose_fuzz_study PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(keypose_fuzz_server PRIVATE nlohmann_json::nlohmann_json)
