find_package(benchmark REQUIRED)

add_executable(beat_bench beat_bench.cpp)
target_link_libraries(beat_bench PRIVATE keypose keypose_warnings benchmark::benchmark)

add_executable(beat_ablation beat_ablation.cpp)
target_link_libraries(beat_ablation PRIVATE keypose keypose_warnings)
target_compile_definitions(beat_ablation PRIVATE KEYPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The capture of bench/report_load: a long synthetic dance (C3D) and its song (MP3).
add_executable(report_load_data report_load_data.cpp)
target_link_libraries(report_load_data PRIVATE keypose keypose_warnings PkgConfig::SNDFILE)

# The motion stage on a long synthetic capture, once per process (its peak memory is read).
add_executable(motion_stage motion_stage.cpp)
target_link_libraries(motion_stage PRIVATE keypose keypose_warnings)

# Each stage of `keypose analyze` at realistic sizes (Google Benchmark).
add_executable(stage_bench stage_bench.cpp)
target_link_libraries(stage_bench PRIVATE keypose keypose_warnings benchmark::benchmark)
