#pragma once
// Error handling at API edges (Drake's DRAKE_THROW_UNLESS). Misuse and malformed input throw
// `arcnav::InputError` with a message naming what is wrong; expected run-time failures are
// values (statuses), never exceptions.

#include <sstream>
#include <stdexcept>
#include <string>

namespace arcnav {

/// Malformed or out-of-range input at a library boundary (bad image, NaN pose, time going
/// backwards, unknown configuration key, ...). The message names the offending field.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] void ThrowInputError(const char* condition, const char* file, int line,
                                  const std::string& message);
}  // namespace internal

}  // namespace arcnav

/// Throws arcnav::InputError with `message` (a streamable expression) unless `condition`.
#define ARCNAV_THROW_UNLESS(condition, message)                           \
  do {                                                                    \
    if (!(condition)) {                                                   \
      std::ostringstream arcnav_throw_stream_;                            \
      arcnav_throw_stream_ << message;                                    \
      ::arcnav::internal::ThrowInputError(#condition, __FILE__, __LINE__, \
                                          arcnav_throw_stream_.str());    \
    }                                                                     \
  } while (false)
