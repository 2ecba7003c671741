cmake_minimum_required(VERSION 3.25)
project(keypose VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Keyposes and low-dimensional representation of dance motion")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(KEYPOSE_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(KEYPOSE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(KEYPOSE_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(KEYPOSE_SANITIZE "Build with address + undefined-behaviour sanitizers" OFF)
set(KEYPOSE_FFT "fftw" CACHE STRING "FFT backend (fftw)")
set_property(CACHE KEYPOSE_FFT PROPERTY STRINGS fftw)

include(GNUInstallDirs)
include(cmake/dependencies.cmake)

add_library(keypose_warnings INTERFACE)
target_compile_options(keypose_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion $<$<BOOL:${KEYPOSE_WERROR}>:-Werror>)
if(KEYPOSE_SANITIZE)
  target_compile_options(keypose_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(keypose_warnings INTERFACE -fsanitize=address,undefined)
endif()

# Assertions for programmer errors stay on in every build (STYLE.md, Errors).
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")

file(GLOB_RECURSE KEYPOSE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)

# The report's page, style and scripts, compiled in (docs/report.md): the binary needs no files.
set(KEYPOSE_REPORT_ASSETS
    report_template=${PROJECT_SOURCE_DIR}/assets/report/report.html
    report_css=${PROJECT_SOURCE_DIR}/assets/report/report.css
    player_js=${PROJECT_SOURCE_DIR}/assets/report/player.js
    report_js=${PROJECT_SOURCE_DIR}/assets/report/report.js
    study_html=${PROJECT_SOURCE_DIR}/assets/study/study.html
    study_js=${PROJECT_SOURCE_DIR}/assets/study/study.js)
set(KEYPOSE_REPORT_ASSET_FILES ${KEYPOSE_REPORT_ASSETS})
list(TRANSFORM KEYPOSE_REPORT_ASSET_FILES REPLACE "^[a-z_]+=" "")
list(JOIN KEYPOSE_REPORT_ASSETS "|" KEYPOSE_REPORT_ASSETS_ARG)
set(KEYPOSE_REPORT_ASSETS_CPP ${PROJECT_BINARY_DIR}/generated/report_assets.cpp)
add_custom_command(
  OUTPUT ${KEYPOSE_REPORT_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${KEYPOSE_REPORT_ASSETS_CPP} -DNAMESPACE=keypose::report::detail
          "-DASSETS=${KEYPOSE_REPORT_ASSETS_ARG}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${KEYPOSE_REPORT_ASSET_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the report's assets"
  VERBATIM)

add_library(keypose ${KEYPOSE_SOURCES} ${KEYPOSE_REPORT_ASSETS_CPP})
add_library(keypose::keypose ALIAS keypose)
target_include_directories(keypose
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(keypose
  PRIVATE $<BUILD_INTERFACE:keypose_warnings>
          Eigen3::Eigen nlohmann_json::nlohmann_json
          PkgConfig::SNDFILE PkgConfig::SAMPLERATE PkgConfig::FFTW3F PkgConfig::SQLITE3 PkgConfig::HTTPLIB Threads::Threads)
target_compile_definitions(keypose PRIVATE KEYPOSE_VERSION="${PROJECT_VERSION}")
# Nothing reads errno after a math call; without it sqrt and friends vectorise.
target_compile_options(keypose PRIVATE -fno-math-errno)
# The per-hop loops of the onset function, the decimator and the beat model: fully optimised in
# every build type but Debug (docs/performance.md).
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_source_files_properties(src/beat/onset.cpp src/beat/halfband.cpp src/beat/hmm.cpp src/beat/tracker.cpp
                              PROPERTIES COMPILE_OPTIONS "-O3")
endif()
set_target_properties(keypose PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(keypose_cli tools/keypose/main.cpp)
target_link_libraries(keypose_cli PRIVATE keypose keypose_warnings CLI11::CLI11)
target_compile_definitions(keypose_cli PRIVATE KEYPOSE_VERSION="${PROJECT_VERSION}")
set_target_properties(keypose_cli PROPERTIES OUTPUT_NAME keypose)

if(KEYPOSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KEYPOSE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installation: `find_package(keypose)` in other projects.
install(TARGETS keypose EXPORT keyposeTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS keypose_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/keypose DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT keyposeTargets NAMESPACE keypose:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keypose)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/keyposeConfig.cmake.in ${PROJECT_BINARY_DIR}/keyposeConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keypose)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/keyposeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/keyposeConfig.cmake ${PROJECT_BINARY_DIR}/keyposeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keypose)
