// EVD_CLONED_PER_ISA: a function compiled once per x86-64 level (AVX-512, AVX2, the baseline), the
// widest the CPU has chosen when the program loads. For a hot loop over GCC vector-extension
// types, which each clone lowers to its own width; nothing vector-typed may cross the call,
// whose ABI would differ between the clones.
#pragma once

// ThreadSanitizer instruments the clones' resolver, which the loader runs before the sanitizer's
// runtime is up (every program crashed before main): its builds keep one copy.
#if defined(__SANITIZE_THREAD__)
#define EVD_CLONED_PER_ISA
#else
#define EVD_CLONED_PER_ISA __attribute__((target_clones("avx512f", "avx2", "default")))
#endif
