#include "arcnav/common/check.h"

#include <sstream>

namespace arcnav::internal {

void ThrowInputError(const char* /*condition*/, const char* /*file*/, int /*line*/,
                     const std::string& message) {
  throw InputError(message);
}

void ThrowInvariantError(const char* condition, const char* file, int line,
                         const std::string& message) {
  std::ostringstream s;
  s << "internal error (" << file << ":" << line << ", " << condition << "): " << message;
  throw InvariantError(s.str());
}

}  // namespace arcnav::internal
