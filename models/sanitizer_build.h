#pragma once
// Whether this binary carries a sanitizer with shadow memory (AddressSanitizer, ThreadSanitizer,
// MemorySanitizer). Their runtimes reserve terabytes of address space before main, so such a
// process cannot start under an RLIMIT_AS cap (`cmg bench`'s memory cap, `ulimit -v`), and its
// address space says nothing about its memory use: the sanitizer builds do not apply the cap and
// skip the tests of it (docs/reliability.md).

namespace cmg {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)  // GCC
inline constexpr bool kShadowMemorySanitizer = true;
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
inline constexpr bool kShadowMemorySanitizer = true;
#else
inline constexpr bool kShadowMemorySanitizer = false;
#endif
#else
inline constexpr bool kShadowMemorySanitizer = false;
#endif

}  // namespace cmg
