// The machinery of the stats document's and the status reply's one serialisation each way
// (stats_snapshot.cpp, daemon_status.cpp; internal, not installed). Each document lists every
// block's keys once, in a function
//
//   template <class IO> void fields(IO& io, Block& b) { io("key", b.member); ... }
//
// that a Writer walks to write the block and a Reader walks to read it, so the two directions
// cannot disagree about a key. The `fields` overloads are found by argument-dependent lookup
// through the Doc tag, which each document declares in its own anonymous namespace beside them:
//
//   struct Doc { using Error = ...; static constexpr bool kNullNumberIsNaN = ...; };
//
// Error(path, what) is what a malformed document throws; kNullNumberIsNaN says whether a plain
// number may be read from null (nlohmann writes a non-finite double as null) or is refused.
//
// The rule of each key, written / read:
//   io(key, v)                     always / required (an optional member: null is nullopt)
//   io.nullable(key, v)            the same, said explicitly for an optional member
//   io.present(key, v)             only when there / absent or null is nullopt
//   io.nullable_or_absent(key, v)  null when not there / absent or null is nullopt (a key added
//                                  after documents that lack it were written)
//   io.present_only(key, v)        only when there / absent is nullopt, null is refused
//   io.defaulted(key, v)           always / absent is T{} (a key added later, not optional)
//   io.constant(key, v, expected)  always / required and must equal `expected`
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace nightsky::json_fields {

template <class T>
struct Kind {
  static constexpr bool optional = false, vector = false, array = false, map = false;
};
template <class T>
struct Kind<std::optional<T>> : Kind<void> {
  static constexpr bool optional = true;
};
template <class T>
struct Kind<std::vector<T>> : Kind<void> {
  static constexpr bool vector = true;
};
template <class T, std::size_t N>
struct Kind<std::array<T, N>> : Kind<void> {
  static constexpr bool array = true;
};
template <class T>
struct Kind<std::map<std::string, T>> : Kind<void> {
  static constexpr bool map = true;
};

/// A struct with its own fields() (not a value, a string or a container).
template <class T>
constexpr bool is_block =
    std::is_class_v<T> && !std::is_same_v<T, std::string> && !Kind<T>::optional &&
    !Kind<T>::vector && !Kind<T>::array && !Kind<T>::map;

template <class Doc>
class Writer {
 public:
  static constexpr bool writing = true;
  nlohmann::json j = nlohmann::json::object();

  template <class T>
  void operator()(const char* key, const T& v) {
    j[key] = put(v);
  }
  template <class T>
  void nullable(const char* key, const std::optional<T>& v) {
    j[key] = put(v);
  }
  template <class T>
  void nullable_or_absent(const char* key, const std::optional<T>& v) {
    j[key] = put(v);
  }
  template <class T>
  void present(const char* key, const std::optional<T>& v) {
    if (v) j[key] = put(*v);
  }
  template <class T>
  void present_only(const char* key, const std::optional<T>& v) {
    present(key, v);
  }
  template <class T>
  void defaulted(const char* key, const T& v) {
    j[key] = put(v);
  }
  void constant(const char* key, const std::string& v, const char* /*expected*/) { j[key] = v; }

  template <class T>
  static nlohmann::json put(const T& v) {
    using K = Kind<T>;
    if constexpr (K::optional) {
      return v ? put(*v) : nlohmann::json(nullptr);
    } else if constexpr (K::vector || K::array) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& e : v) a.push_back(put(e));
      return a;
    } else if constexpr (K::map) {
      nlohmann::json o = nlohmann::json::object();
      for (const auto& [k, e] : v) o[k] = put(e);
      return o;
    } else if constexpr (is_block<T>) {
      Writer w;
      fields(w, const_cast<T&>(v));  // fields() only reads through a Writer
      return std::move(w.j);
    } else {
      return nlohmann::json(v);
    }
  }
};

template <class Doc>
class Reader {
 public:
  static constexpr bool writing = false;

  /// `what` names the document in the errors (e.g. "stats document"); `path` is o's dotted key.
  Reader(const nlohmann::json& o, std::string path, const char* what)
      : o_(o), path_(std::move(path)), what_(what) {
    if (!o_.is_object()) fail(path_.empty() ? "(document)" : path_, "an object", o_);
  }

  template <class T>
  void operator()(const char* key, T& out) {
    const auto it = o_.find(key);
    if (it == o_.end()) {
      const std::string p = at(key);
      throw typename Doc::Error(p, std::string(what_) + ": `" + p + "` is missing");
    }
    get(*it, at(key), out);
  }
  template <class T>
  void nullable(const char* key, std::optional<T>& out) {
    (*this)(key, out);
  }
  template <class T>
  void nullable_or_absent(const char* key, std::optional<T>& out) {
    present(key, out);
  }
  template <class T>
  void present(const char* key, std::optional<T>& out) {
    const auto it = o_.find(key);
    if (it == o_.end()) {
      out.reset();
    } else {
      get(*it, at(key), out);
    }
  }
  template <class T>
  void present_only(const char* key, std::optional<T>& out) {
    const auto it = o_.find(key);
    if (it == o_.end()) {
      out.reset();
      return;
    }
    T value{};
    get(*it, at(key), value);
    out = std::move(value);
  }
  template <class T>
  void defaulted(const char* key, T& out) {
    if (o_.contains(key)) {
      (*this)(key, out);
    } else {
      out = T{};
    }
  }
  void constant(const char* key, std::string& out, const char* expected) {
    (*this)(key, out);
    if (out != expected) {
      const std::string p = at(key);
      throw typename Doc::Error(p, std::string(what_) + ": `" + p + "`: expected \"" + expected +
                                       "\", found \"" + out + "\"");
    }
  }

 private:
  static std::string join(const std::string& p, const std::string& key) {
    return p.empty() ? key : p + "." + key;
  }
  std::string at(const std::string& key) const { return join(path_, key); }

  [[noreturn]] void fail(const std::string& p, const std::string& expected,
                         const nlohmann::json& v) const {
    throw typename Doc::Error(p, std::string(what_) + ": `" + p + "`: expected " + expected +
                                     ", found " + (v.is_null() ? "null" : v.type_name()));
  }

  template <class T>
  void get(const nlohmann::json& v, const std::string& p, T& out) const {
    using K = Kind<T>;
    if constexpr (K::optional) {
      if (v.is_null()) {
        out.reset();
        return;
      }
      typename T::value_type value{};
      get(v, p, value);
      out = std::move(value);
    } else if constexpr (K::vector) {
      if (!v.is_array()) fail(p, "an array", v);
      out.clear();
      out.reserve(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        typename T::value_type e{};
        get(v[i], p + "[" + std::to_string(i) + "]", e);
        out.push_back(std::move(e));
      }
    } else if constexpr (K::array) {
      if (!v.is_array() || v.size() != out.size())
        fail(p, "an array of " + std::to_string(out.size()), v);
      for (std::size_t i = 0; i < out.size(); ++i)
        get(v[i], p + "[" + std::to_string(i) + "]", out[i]);
    } else if constexpr (K::map) {
      if (!v.is_object()) fail(p, "an object", v);
      out.clear();
      for (const auto& [k, e] : v.items()) get(e, join(p, k), out[k]);
    } else if constexpr (is_block<T>) {
      Reader r(v, p, what_);
      fields(r, out);
    } else {
      get_value(v, p, out);
    }
  }

  template <class T>
  void get_value(const nlohmann::json& v, const std::string& p, T& out) const {
    if constexpr (std::is_same_v<T, std::string>) {
      if (!v.is_string()) fail(p, "a string", v);
      out = v.get<std::string>();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!v.is_boolean()) fail(p, "true or false", v);
      out = v.get<bool>();
    } else if constexpr (std::is_same_v<T, double>) {
      if (Doc::kNullNumberIsNaN && v.is_null()) {
        out = std::numeric_limits<double>::quiet_NaN();  // nlohmann's dump() of a non-finite one
      } else {
        if (!v.is_number()) fail(p, "a number", v);
        out = v.get<double>();
      }
    } else if constexpr (std::is_same_v<T, std::uint64_t>) {
      // Built in C++, a count may be a signed integer; parsed, it is an unsigned one.
      if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
        fail(p, "a non-negative integer", v);
      out = v.get<std::uint64_t>();
    } else if constexpr (std::is_same_v<T, int>) {
      if (!v.is_number_integer() || v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
          v.get<std::int64_t>() > std::numeric_limits<int>::max())
        fail(p, "a small integer", v);
      out = v.get<int>();
    } else {
      static_assert(std::is_same_v<T, std::int64_t>);
      if (!v.is_number_integer()) fail(p, "an integer", v);
      out = v.get<std::int64_t>();
    }
  }

  const nlohmann::json& o_;
  std::string path_;
  const char* what_;  ///< what the errors call the document
};

}  // namespace nightsky::json_fields
