#include "arcnav/common/check.h"

namespace arcnav::internal {

void ThrowInputError(const char* /*condition*/, const char* /*file*/, int /*line*/,
                     const std::string& message) {
  throw InputError(message);
}

}  // namespace arcnav::internal
