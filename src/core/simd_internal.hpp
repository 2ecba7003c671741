// Hot loops built for more than one instruction set, the best one chosen when the program loads
// (GCC/Clang function multi-versioning, an ifunc). Only instruction sets that need no change in
// the operations: AVX2 without FMA contraction (the build is ISO C++, -ffp-contract=off), so a
// loop gives the same numbers on every x86-64 machine. Elsewhere: one portable build.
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
#define KEYPOSE_HOT_LOOP [[gnu::target_clones("avx2", "default")]]
#else
#define KEYPOSE_HOT_LOOP
#endif
