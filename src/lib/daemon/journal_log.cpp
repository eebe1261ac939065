#include "nightsky/daemon/journal_log.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>

namespace nightsky {

namespace {

/// The "%*" flag: "<N>" with N the journal priority of the message's level.
class JournalPriorityFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const char text[3] = {'<', static_cast<char>('0' + journal_priority(msg.level)), '>'};
    dest.append(text, text + 3);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JournalPriorityFlag>();
  }
};

template <class T>
bool parse_decimal(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

}  // namespace

bool journal_stream_names(const char* journal_stream, dev_t dev, ino_t ino) {
  if (journal_stream == nullptr) return false;
  const std::string_view v(journal_stream);
  const auto colon = v.find(':');
  if (colon == std::string_view::npos) return false;
  unsigned long long d = 0, i = 0;
  if (!parse_decimal(v.substr(0, colon), d) || !parse_decimal(v.substr(colon + 1), i)) {
    return false;
  }
  return d == static_cast<unsigned long long>(dev) && i == static_cast<unsigned long long>(ino);
}

bool stderr_is_journal() {
  const char* env = std::getenv("JOURNAL_STREAM");
  if (env == nullptr) return false;
  struct stat st {};
  if (::fstat(STDERR_FILENO, &st) != 0) return false;
  return journal_stream_names(env, st.st_dev, st.st_ino);
}

int journal_priority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::critical:
      return 2;  // LOG_CRIT
    case spdlog::level::err:
      return 3;  // LOG_ERR
    case spdlog::level::warn:
      return 4;  // LOG_WARNING
    case spdlog::level::info:
      return 6;  // LOG_INFO
    case spdlog::level::debug:
    case spdlog::level::trace:
    default:
      return 7;  // LOG_DEBUG
  }
}

std::string log_pattern(bool journal) {
  // The second is spdlog's default ("%+"), spelled out; the level is coloured on a terminal only.
  return journal ? "%*%v" : "[%Y-%m-%d %H:%M:%S.%e] [%n] [%^%l%$] %v";
}

std::unique_ptr<spdlog::formatter> make_log_formatter(bool journal) {
  auto f = std::make_unique<spdlog::pattern_formatter>();
  f->add_flag<JournalPriorityFlag>('*').set_pattern(log_pattern(journal));
  return f;
}

bool setup_daemon_logging(const std::string& name, spdlog::level::level_enum level) {
  const bool journal = stderr_is_journal();
  auto logger = spdlog::stderr_color_mt(name);
  logger->set_formatter(make_log_formatter(journal));
  spdlog::set_default_logger(logger);
  spdlog::set_level(level);
  return journal;
}

}  // namespace nightsky
