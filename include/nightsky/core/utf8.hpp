// Text from outside (the tracker's PING identification, a client's mark, a path on the command
// line) is bytes; JSON text is UTF-8 (RFC 8259 section 8.1). Where such bytes enter a document
// they pass through sanitize_utf8(): every ill-formed sequence becomes U+FFFD, so no dump can
// throw (nlohmann's type_error.316) and no reader gets bytes it cannot decode. The rule is
// "substitution of maximal subparts" (Unicode 15, section 3.9, U+FFFD substitution; the WHATWG
// encoding standard does the same): one U+FFFD per maximal prefix of a well-formed sequence, or
// per single byte that starts none. docs/stats-json-extensions.md states it for users.
#pragma once

#include "nightsky/core/layer.hpp"

#include <string>
#include <string_view>

namespace nightsky {

/// U+FFFD REPLACEMENT CHARACTER, UTF-8 encoded.
inline constexpr std::string_view kUtf8Replacement = "\xEF\xBF\xBD";

/// True when `s` is well-formed UTF-8 (RFC 3629: shortest form, no surrogates, <= U+10FFFF).
bool is_valid_utf8(std::string_view s);

/// `s` with each ill-formed sequence replaced by U+FFFD (maximal subparts); well-formed text,
/// NUL and control characters included, is returned unchanged.
std::string sanitize_utf8(std::string_view s);

}  // namespace nightsky
