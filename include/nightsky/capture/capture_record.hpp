// One line of a capture file, version 1 (capture-format.md): `<t_ns> <dir> <hex>` for the bytes
// of the tracker link, `<t_ns> ev <text>` for events (clock status, marks: a free text or JSON
// payload on one line), and room for other record types, which v1 readers skip and count.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace nightsky {

/// The first line of every v1 capture.
inline constexpr std::string_view kCaptureMagicV1 = "# nightsky-capture 1";

/// An allocator that leaves new elements uninitialised where std::allocator zeroes them: the
/// reader sizes a record's bytes for every record and then writes each of them.
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  UninitialisedAllocator() = default;
  template <class U>
  UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;  // default-, not value-initialised
  }
};

struct CaptureRecord {
  /// Raw bytes; a std::vector whose resize does not zero what it adds.
  using Bytes = std::vector<std::uint8_t, UninitialisedAllocator<std::uint8_t>>;

  enum class Dir : std::uint8_t {
    tx,     ///< host -> tracker bytes, t_ns = when the write finished
    rx,     ///< tracker -> host bytes, t_ns = when the read returned
    ev,     ///< event; payload in text
    other,  ///< a record type this version does not know; word in type, rest of line in text
  };

  std::int64_t t_ns = 0;  ///< ns since 1970-01-01T00:00:00 UTC, POSIX count (CLOCK_REALTIME)
  Dir dir = Dir::tx;
  Bytes bytes;           ///< tx / rx: raw wire bytes (SLIP escaped, FENDs included)
  std::string text;      ///< ev: payload; other: the rest of the line after the type
  std::string type;      ///< the record type word as written ("tx", "rx", "ev", ...)
  std::size_t line = 0;  ///< 1-based line number in the file (reader only)
};

/// "tx", "rx", "ev", "other".
std::string_view to_string(CaptureRecord::Dir d) noexcept;

/// `# key: value` header comments, in file order.
using CaptureMetadata = std::vector<std::pair<std::string, std::string>>;

/// An expected failure reading or writing a capture; names the file and, when it is about one
/// line, its 1-based number.
struct CaptureError {
  std::string path;
  std::size_t line = 0;  ///< 0: not about a line (open, read, write)
  int errno_value = 0;   ///< 0: not a system error
  std::string message;

  /// "path:line: message" or "path: message: strerror".
  std::string to_string() const;
};

}  // namespace nightsky
