#pragma once

// Compiler- and CPU-specific constructs, chosen at compile time. Every specialised path has a
// plain C++ fallback that gives the same results, bit for bit, and a test that compares the two
// on x86-64 (where both are compiled). planner/ also compiles for aarch64, where only the
// fallbacks are used. Defining CANOPY_FORCE_PORTABLE selects the fallbacks everywhere.

// GCC's generic vector extension with __builtin_shuffle (clang spells the shuffle differently),
// used on x86-64 only: CANOPY_HAVE_GNU_VECTORS is 1 there, else 0.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(CANOPY_FORCE_PORTABLE)
#define CANOPY_HAVE_GNU_VECTORS 1
#else
#define CANOPY_HAVE_GNU_VECTORS 0
#endif

// Function multi-versioning: a function marked CANOPY_TARGET_CLONES_AVX2 is compiled for AVX2
// and for the baseline x86-64, and the loader picks the one the CPU runs. Neither clone may use
// FMA (AVX2 does not imply it), so both give the same floating-point results. Elsewhere the mark
// expands to nothing and the function is compiled once.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(CANOPY_FORCE_PORTABLE)
#define CANOPY_HAVE_X86_TARGET_CLONES 1
#define CANOPY_TARGET_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define CANOPY_HAVE_X86_TARGET_CLONES 0
#define CANOPY_TARGET_CLONES_AVX2
#endif

// Optimisation hints, which never change a result: forced inlining of a lambda (placed after
// its parameter list) and a prefetch of a cache line about to be written. Without GNU C they
// expand to nothing.
#if defined(__GNUC__) && !defined(CANOPY_FORCE_PORTABLE)
#define CANOPY_ALWAYS_INLINE_LAMBDA __attribute__((always_inline))
#define CANOPY_PREFETCH_FOR_WRITE(address) __builtin_prefetch((address), 1)
#else
#define CANOPY_ALWAYS_INLINE_LAMBDA
#define CANOPY_PREFETCH_FOR_WRITE(address) static_cast<void>(address)
#endif
