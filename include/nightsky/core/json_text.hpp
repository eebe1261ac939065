// The one way nightsky turns a JSON document into text. A string that is not UTF-8 (a path given
// on the command line, a USB descriptor, anything sanitize_utf8() did not see) is written with
// U+FFFD instead of making nlohmann's dump() throw type_error.316: a document is never lost to
// one bad byte. A template, so that core does not depend on nlohmann_json.
#pragma once

#include "nightsky/core/layer.hpp"

#include <string>

namespace nightsky {

/// j.dump(indent) with invalid UTF-8 replaced (U+FFFD); indent -1: one line.
template <class Json>
std::string json_text(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

}  // namespace nightsky
