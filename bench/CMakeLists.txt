find_package(benchmark REQUIRED)

add_executable(beat_bench beat_bench.cpp)
target_link_libraries(beat_bench PRIVATE keypose keypose_warnings benchmark::benchmark)
