// A UTC instant from its ISO 8601 text, for tests that name their dates (core only, so that any
// module's tests may include it).
#pragma once

#include "nightsky/core/time.hpp"

namespace nightsky::test {

inline UtcNs utc(const char* iso) {
  return *parse_utc_iso(iso);
}

}  // namespace nightsky::test
