#include "tools/cli.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/suggest.h"

namespace rolab::tools {

namespace {

bool contains(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

}  // namespace

Args::Args(std::string cmd, const std::vector<std::string>& argv, OptionSpec spec)
    : cmd_(std::move(cmd)), spec_(std::move(spec)) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "-h" && contains(spec_.flags, "--help")) {
      set_flags_.push_back("--help");
      continue;
    }
    if (a.rfind("--", 0) != 0 || a == "--") {
      positional_.push_back(a);
      continue;
    }
    std::string key = a, value;
    const auto eq = a.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      key = a.substr(0, eq);
      value = a.substr(eq + 1);
    }
    if (contains(spec_.flags, key)) {
      if (inline_value) throw UsageError(key + " takes no value");
      set_flags_.push_back(key);
      continue;
    }
    const bool single = contains(spec_.valued, key);
    if (!single && !contains(spec_.repeated, key)) {
      std::vector<std::string> known = spec_.flags;
      known.insert(known.end(), spec_.valued.begin(), spec_.valued.end());
      known.insert(known.end(), spec_.repeated.begin(), spec_.repeated.end());
      throw UsageError(unknownOptionMessage(cmd_, key, known));
    }
    if (!inline_value) {
      if (i + 1 >= argv.size()) throw UsageError(key + " needs a value");
      value = argv[++i];
    }
    std::vector<std::string>& slot = values_[key];
    if (single && !slot.empty()) throw UsageError(key + " given more than once");
    slot.push_back(std::move(value));
  }
}

bool Args::flag(const std::string& name) const { return contains(set_flags_, name); }

std::optional<std::string> Args::value(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second.front();
}

std::vector<std::string> Args::values(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

long Args::whole(const std::string& name, long fallback, long min, long max) const {
  const auto v = value(name);
  return v ? parseWhole(name, *v, min, max) : fallback;
}

std::uint64_t Args::seed(const std::string& name, std::uint64_t fallback) const {
  const auto v = value(name);
  return v ? parseSeed(name, *v) : fallback;
}

std::string unknownOptionMessage(const std::string& cmd, const std::string& typed,
                                 const std::vector<std::string>& known) {
  const std::string message = "unknown option '" + typed + "'";
  if (const auto near = closestMatch(typed, known)) return message + "; did you mean '" + *near + "'?";
  return message + " (see rolab " + cmd + " --help)";
}

long parseWhole(const std::string& option, const std::string& text, long min, long max) {
  long v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v < min || (max != Args::kNoMax && v > max)) {
    const std::string range = max == Args::kNoMax ? ">= " + std::to_string(min)
                                                   : "from " + std::to_string(min) + " to " + std::to_string(max);
    throw UsageError(option + " expects a whole number " + range + ", got '" + text + "'");
  }
  return v;
}

std::uint64_t parseSeed(const std::string& option, const std::string& text) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end)
    throw UsageError(option + " expects a whole number >= 0, got '" + text + "'");
  return v;
}

double parsePositive(const std::string& option, const std::string& text, const std::string& unit) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0.0) || !std::isfinite(v))
    throw UsageError(option + " expects a positive number" + (unit.empty() ? "" : " of " + unit) + ", got '" + text +
                     "'");
  return v;
}

int reportFailure(const std::string& cmd, const std::exception& e, int status) {
  std::fprintf(stderr, "rolab %s: %s\n", cmd.c_str(), e.what());
  return status;
}

}  // namespace rolab::tools
