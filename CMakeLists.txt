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
# libFuzzer targets of every reader (fuzz/, docs/fuzzing.md): clang only; the library is built
# with fuzzer-no-link + ASan + UBSan coverage, so configure a build folder of its own
# (scripts/fuzz uses build-fuzz).
option(KEYPOSE_FUZZ "Build the libFuzzer targets (clang; instruments the whole library)" OFF)
set(KEYPOSE_FFT "fftw" CACHE STRING "FFT backend (fftw)")
set_property(CACHE KEYPOSE_FFT PROPERTY STRINGS fftw)

include(GNUInstallDirs)
include(cmake/dependencies.cmake)

add_library(keypose_warnings INTERFACE)
target_compile_options(keypose_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion $<$<BOOL:${KEYPOSE_WERROR}>:-Werror>)
if(KEYPOSE_SANITIZE)
  # -O1 in the Debug build: the suite runs under the sanitizers in 568 s against 987 s at -O0
  # (ctest -j2 on the 2-core dev machine, 2026-12-25), and ASan and UBSan still see every access
  # and operation. GCC's -Wmaybe-uninitialized is off in this build
  # only: with the sanitizers' instrumentation at -O1 it reports std::regex's own std::function
  # members (libstdc++ 12), which the -O2 build, where the warning stays on, does not.
  target_compile_options(keypose_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined $<$<CONFIG:Debug>:-O1 -Wno-maybe-uninitialized>)
  target_link_options(keypose_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(KEYPOSE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "KEYPOSE_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz does)")
  endif()
  if(KEYPOSE_SANITIZE)
    message(FATAL_ERROR "KEYPOSE_FUZZ=ON already builds with address + undefined-behaviour "
                        "sanitizers: leave KEYPOSE_SANITIZE off")
  endif()
  # Every target of this folder, the library included: coverage for the fuzzer, and sanitizers
  # that abort on the first report (a report is a crash to the fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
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
          PkgConfig::SNDFILE PkgConfig::SAMPLERATE PkgConfig::FFTW3F PkgConfig::SQLITE3 PkgConfig::HTTPLIB PkgConfig::ASSIMP Threads::Threads
          ${OPENBLAS_SERIAL_LIBRARY})
target_include_directories(keypose SYSTEM PRIVATE ${OPENBLAS_SERIAL_INCLUDE_DIR})
target_compile_definitions(keypose PRIVATE KEYPOSE_VERSION="${PROJECT_VERSION}")
# Nothing reads errno after a math call; without it sqrt and friends vectorise. No contraction
# of a * b + c into one FMA (GCC contracts in C++ whenever the target has FMA, as the AVX-512
# versions of the hot loops do): the same numbers on every x86-64 (src/core/simd_internal.hpp).
target_compile_options(keypose PRIVATE -fno-math-errno -ffp-contract=off)
# The per-hop loops of the onset function, the decimator and the beat model, the per-frame loops
# of the energy and of PCA: fully optimised in every build type but Debug (docs/performance.md).
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_source_files_properties(src/beat/onset.cpp src/beat/halfband.cpp src/beat/hmm.cpp src/beat/tracker.cpp
                              src/pause/energy.cpp src/reduce/pca.cpp
                              PROPERTIES COMPILE_OPTIONS "-O3")
endif()
set_target_properties(keypose PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(keypose_cli tools/keypose/main.cpp)
target_link_libraries(keypose_cli PRIVATE keypose keypose_warnings CLI11::CLI11)
target_compile_definitions(keypose_cli PRIVATE KEYPOSE_VERSION="${PROJECT_VERSION}")
set_target_properties(keypose_cli PROPERTIES OUTPUT_NAME keypose)

# The Python module `keypose` (python/, docs/python.md): on by default when Python 3 with its
# headers and pybind11 are found. Debian's /usr/bin/python3 is preferred over another python3 on
# the PATH: the module is for the interpreter whose NumPy and pytest Debian installs.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 2.6 CONFIG QUIET)
if(Python3_Development.Module_FOUND AND pybind11_FOUND AND NOT KEYPOSE_SANITIZE
   AND NOT KEYPOSE_FUZZ)
  set(KEYPOSE_PYTHON_DEFAULT ON)
else()
  set(KEYPOSE_PYTHON_DEFAULT OFF)
endif()
option(KEYPOSE_PYTHON "Build the Python module keypose (pybind11)" ${KEYPOSE_PYTHON_DEFAULT})
# Why the module is not built, for the configure log and the skipped tests ("" when it is).
set(KEYPOSE_PYTHON_SKIP_REASON "")
if(KEYPOSE_PYTHON AND KEYPOSE_SANITIZE)
  # An extension module loads into an interpreter that is not built with ASan; LD_PRELOADing the
  # runtime into Python reports CPython's own allocations. The sanitizer build covers the library
  # through the C++ tests; the module is checked by the regular build.
  set(KEYPOSE_PYTHON_SKIP_REASON "the sanitizer build (KEYPOSE_SANITIZE=ON) does not build the Python module")
elseif(KEYPOSE_PYTHON)
  if(NOT Python3_Development.Module_FOUND OR NOT pybind11_FOUND)
    set(missing)
    if(NOT Python3_Development.Module_FOUND)
      list(APPEND missing "the headers of ${Python3_EXECUTABLE} (python3-dev)")
    endif()
    if(NOT pybind11_FOUND)
      list(APPEND missing "pybind11 (pybind11-dev)")
    endif()
    list(JOIN missing " and " missing)
    message(FATAL_ERROR "KEYPOSE_PYTHON=ON, but the Python module cannot be built: ${missing} not "
                        "found. Run scripts/install-deps, or configure with -DKEYPOSE_PYTHON=OFF.")
  endif()
  add_subdirectory(python)
elseif(KEYPOSE_SANITIZE)
  set(KEYPOSE_PYTHON_SKIP_REASON "the sanitizer build (KEYPOSE_SANITIZE=ON) does not build the Python module")
elseif(NOT Python3_Development.Module_FOUND OR NOT pybind11_FOUND)
  set(KEYPOSE_PYTHON_SKIP_REASON "the Python module is not built: pybind11 or the python3 headers not found (scripts/install-deps installs them)")
else()
  set(KEYPOSE_PYTHON_SKIP_REASON "the Python module is not built (configured with -DKEYPOSE_PYTHON=OFF)")
endif()
if(KEYPOSE_PYTHON_SKIP_REASON)
  message(STATUS "keypose: Python module off: ${KEYPOSE_PYTHON_SKIP_REASON}")
endif()

if(KEYPOSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KEYPOSE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(KEYPOSE_FUZZ)
  add_subdirectory(fuzz)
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
