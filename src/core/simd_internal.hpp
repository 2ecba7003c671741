// Hot loops built for more than one instruction set, the best one chosen when the program loads
// (GCC/Clang function multi-versioning, an ifunc): AVX-512, AVX2, and any x86-64. Only changes
// that leave the operations as written: the library is built with -ffp-contract=off
// (CMakeLists.txt), so no a * b + c becomes an FMA where the target has one, and a loop gives
// the same numbers on every x86-64 machine. A function called from a hot loop is compiled into
// its versions only when inlined ([[gnu::always_inline]] on templates that would not be).
// Elsewhere: one portable build.
#pragma once

// Not under the sanitizers: their builds are for finding bugs, and one version is enough.
#if defined(__SANITIZE_ADDRESS__)
#define KEYPOSE_ONE_VERSION 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define KEYPOSE_ONE_VERSION 1
#endif
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(KEYPOSE_ONE_VERSION)
#define KEYPOSE_HOT_LOOP [[gnu::target_clones("avx512f", "avx2", "default")]]
#else
#define KEYPOSE_HOT_LOOP
#endif
