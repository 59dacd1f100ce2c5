#include "common/error.h"

#include <sstream>

namespace pm {

void assertion_failed(const char* expr, const char* file, int line) {
  std::ostringstream msg;
  msg << "internal invariant broken: " << expr << " (" << file << ":" << line << ")";
  throw InternalError(msg.str());
}

}  // namespace pm
