#pragma once
/// @file format.h
/// @brief printf-style formatting appended to a std::string, never truncated: a finite but huge
/// value ("%.9f" of 1e300 is 310 characters) gets all its characters and its line stays whole.
#include <cstdarg>
#include <cstdio>
#include <string>

namespace rolab {

/// Appends printf(fmt, ...) to `out` (the "C" locale's formatting, as snprintf gives it).
[[gnu::format(printf, 2, 3)]] inline void appendFormat(std::string& out, const char* fmt, ...) {
  char small[256];
  va_list args;
  va_start(args, fmt);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(small, sizeof small, fmt, args);
  va_end(args);
  if (n < 0) {
    va_end(again);
    return;
  }
  if (static_cast<std::size_t>(n) < sizeof small) {
    out.append(small, static_cast<std::size_t>(n));
  } else {
    const std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(n) + 1);
    std::vsnprintf(out.data() + at, static_cast<std::size_t>(n) + 1, fmt, again);
    out.resize(at + static_cast<std::size_t>(n));
  }
  va_end(again);
}

}  // namespace rolab
