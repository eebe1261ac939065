// libFuzzer target: the configuration loader (config/config.hpp) with arbitrary bytes as TOML
// text. A syntax error, an unknown key, a wrong type or a value out of range must come back as
// one ConfigError naming the key; any other exception is a bug (uncaught: the fuzzer reports
// it). A configuration that loads must pass validate_config, and its to_toml() (what nightskyd
// records in every capture) must load back to the same configuration. Seeds:
// tests/fuzz/corpus_config/ (config/nightsky.toml among them).
#include <cstdint>
#include <cstdio>
#include <string>

#include "nightsky/config/config.hpp"

#define NIGHTSKY_FUZZ_TARGET "fuzz_config"
#include "fuzz_check.hpp"

using nightsky::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nightsky;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Config c;
  try {
    c = load_config_string(text, "fuzz.toml");
  } catch (const ConfigError& e) {
    check(!e.problems().empty(), "a ConfigError lists its problems");
    for (const auto& p : e.problems()) check(p.rfind("fuzz.toml", 0) == 0, "each names the file");
    return 0;
  }
  try {
    validate_config(c);
  } catch (const ConfigError&) {
    check(false, "a loaded configuration validates");
  }
  const std::string recorded = to_toml(c);
  Config back;
  try {
    back = load_config_string(recorded, "recorded");
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n---\n%s\n", e.what(), recorded.c_str());
    check(false, "to_toml() loads back");
  }
  check(config_differences(c, back).empty(), "to_toml() loads back to the same configuration");
  check(to_toml(back) == recorded, "to_toml() is a fixed point");
  return 0;
}
