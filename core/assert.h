#pragma once
/// @file assert.h
/// @brief ROLAB_ASSERT: programmer-misuse checks, compiled out with NDEBUG (like MANIF_ASSERT).
/// Bad input (files, YAML, devices) is never checked with this: it is reported as an error.
#include <cstdio>
#include <cstdlib>

#ifdef NDEBUG
#define ROLAB_ASSERT(cond, msg) ((void)0)
#else
#define ROLAB_ASSERT(cond, msg)                                                           \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "%s:%d: assertion failed: %s (%s)\n", __FILE__, __LINE__, #cond, \
                   msg);                                                                  \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)
#endif
