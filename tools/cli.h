#pragma once
/// @file cli.h
/// @brief The one command-line layer of every rolab sub-command: the option parser, the usage
/// error, the number parsers and the failure report. The same mistake gets the same message in
/// every command:
///   unknown option    "unknown option '--x'; did you mean '--y'?" (within core/suggest.h's edit
///                     limit), else "unknown option '--x' (see rolab CMD --help)"
///   missing value     "--x needs a value"          flag given a value  "--x takes no value"
///   single option twice "--x given more than once"
///   bad number        "--x expects a whole number >= 1, got 'abc'" (names the option)
/// Options are spelled `--k v` or `--k=v`; `-h` is `--help` where `--help` is declared. An argument
/// not starting with "--" (and "--" itself) is positional.
#include <cstdint>
#include <exception>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rolab::tools {

/// Bad usage or bad input: reported as "rolab <cmd>: message" with exit status 2 (nothing written).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The declared options of a command.
struct OptionSpec {
  std::vector<std::string> flags;     ///< take no value, e.g. --quiet
  std::vector<std::string> valued;    ///< one value, at most once, e.g. --out DIR
  std::vector<std::string> repeated;  ///< one value each time, any number of times, e.g. --set k=v
};

/// The parsed command line. Throws UsageError (messages above) on construction.
class Args {
 public:
  /// `cmd` is the sub-command's name ("run"), used in "see rolab run --help".
  Args(std::string cmd, const std::vector<std::string>& argv, OptionSpec spec);

  bool flag(const std::string& name) const;
  /// The value of a single option, or nullopt.
  std::optional<std::string> value(const std::string& name) const;
  /// Every value of a repeated option, in command-line order.
  std::vector<std::string> values(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }

  /// The option's value as a whole number in [min, max] (parseWhole), or `fallback` when absent.
  long whole(const std::string& name, long fallback, long min, long max = kNoMax) const;
  /// The option's value as a seed (parseSeed), or `fallback` when absent.
  std::uint64_t seed(const std::string& name, std::uint64_t fallback) const;

  static constexpr long kNoMax = -1;

 private:
  std::string cmd_;
  OptionSpec spec_;
  std::vector<std::string> positional_, set_flags_;
  std::map<std::string, std::vector<std::string>> values_;
};

/// "unknown option '--x'; did you mean '--y'?" or "unknown option '--x' (see rolab CMD --help)".
std::string unknownOptionMessage(const std::string& cmd, const std::string& typed,
                                 const std::vector<std::string>& known);

/// `text` as a whole number in [min, max] (max = Args::kNoMax: no upper limit); else UsageError
/// "OPTION expects a whole number >= MIN, got 'TEXT'" (or "from MIN to MAX").
long parseWhole(const std::string& option, const std::string& text, long min, long max = Args::kNoMax);
/// `text` as a 64-bit seed (a whole number >= 0); else UsageError naming `option`.
std::uint64_t parseSeed(const std::string& option, const std::string& text);
/// `text` as a finite number > 0; else UsageError "OPTION expects a positive number[ of UNIT], got 'TEXT'".
double parsePositive(const std::string& option, const std::string& text, const std::string& unit = "");

/// Prints "rolab CMD: what" on stderr and returns `status`.
int reportFailure(const std::string& cmd, const std::exception& e, int status);

}  // namespace rolab::tools
