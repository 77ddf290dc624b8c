#pragma once
// ANTISWAY_UNDER_SANITIZER: 1 in ASan/TSan builds (GCC defines __SANITIZE_*__, clang has
// __has_feature). Tests that count page faults skip there: the sanitizers fault in their own
// shadow memory on the test's first touches.

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ANTISWAY_UNDER_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define ANTISWAY_UNDER_SANITIZER 1
#endif
#endif
#ifndef ANTISWAY_UNDER_SANITIZER
#define ANTISWAY_UNDER_SANITIZER 0
#endif
