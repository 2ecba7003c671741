# Every dependency is a Debian 12 package installed by scripts/install-deps.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile>=1.1)      # 1.1 adds MP3
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate>=0.2)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3>=3.7.11)  # the study's vote store; 3.7.11: multi-row VALUES
# `keypose study serve`: cpp-httplib. Debian builds it as a library (libcpp-httplib.so) whose
# pkg-config file carries the feature macros the header must see (the class layouts depend on them).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
# FBX, glTF 2.0 and Collada animations (src/io/animation.cpp): Debian's assimp.
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp>=5.2)
find_path(HTTPLIB_HEADER_DIR httplib.h HINTS ${HTTPLIB_INCLUDEDIR} REQUIRED)
if(KEYPOSE_FFT STREQUAL "fftw")
  pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f>=3.3)
else()
  message(FATAL_ERROR "KEYPOSE_FFT=${KEYPOSE_FFT}: the only backend is fftw")
endif()
# PCA's covariance and projections (src/reduce/pca.cpp): OpenBLAS, the serial build, so that a
# process's threads are the ones keypose starts (batch --jobs, the audio decoder) and "per core"
# means one core. Debian's OpenBLAS picks its kernels for the CPU at run time (DYNAMIC_ARCH).
set(KEYPOSE_OPENBLAS_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial)
find_library(OPENBLAS_SERIAL_LIBRARY openblas PATHS ${KEYPOSE_OPENBLAS_DIR} NO_DEFAULT_PATH REQUIRED)
find_path(OPENBLAS_SERIAL_INCLUDE_DIR cblas.h
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial NO_DEFAULT_PATH REQUIRED)
# The library sits outside the loader's default folders: binaries find it by their run path.
list(APPEND CMAKE_BUILD_RPATH ${KEYPOSE_OPENBLAS_DIR})
list(APPEND CMAKE_INSTALL_RPATH ${KEYPOSE_OPENBLAS_DIR})
