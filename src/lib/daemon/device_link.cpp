#include "nightsky/daemon/device_link.hpp"

#include <array>
#include <cerrno>
#include <utility>

#include <spdlog/spdlog.h>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

/// Resolved node of `path`, empty when it does not exist.
std::string device_node_of(const std::string& path) {
  auto r = resolve_device_path(path);
  return r ? r.value() : std::string{};
}

}  // namespace

DeviceLink::DeviceLink(EventLoop& loop, std::string path, int baud, Opener open, Listener& listener)
    : loop_(loop),
      path_(std::move(path)),
      baud_(baud),
      open_(std::move(open)),
      listener_(listener) {}

DeviceLink::~DeviceLink() {
  close_port();
  if (reopen_timer_ != 0) loop_.cancel_timer(reopen_timer_);
}

std::string DeviceLink::description() const {
  return port_ ? describe(port_->info()) : std::string{};
}

StatusDevice DeviceLink::status(const std::string& identification) const {
  StatusDevice d;
  d.path = path_;
  d.open = is_open();
  if (d.open) {
    d.node = node_;
    d.description = description();
  }
  d.identification = identification;
  d.reconnects = counters_.reconnects;
  d.losses = counters_.device_losses;
  d.open_failures = counters_.open_failures;
  return d;
}

void DeviceLink::install(SerialPort port) {
  spdlog::info("device open: {} ({})", describe(port.info()),
               port.backend() == SerialPort::Backend::termios ? "termios" : "libserialport");
  node_ = port.info().path;
  port_.emplace(std::move(port));
  auto w = loop_.watch(port_->fd(), Interest::read, [this](IoEvents ev) { on_port_event(ev); });
  if (!w) {
    spdlog::error("cannot watch the port: {}", w.error().message);
    port_.reset();
    node_.clear();
    schedule_reopen(reconnect_.backoff());
    return;
  }
  watch_ = w.value();
  reconnect_.opened();
  listener_.on_open(port_->path(), node_, describe(port_->info()));
}

void DeviceLink::close() {
  closed_ = true;
  close_port();
  if (reopen_timer_ != 0) {
    loop_.cancel_timer(reopen_timer_);
    reopen_timer_ = 0;
  }
}

void DeviceLink::close_port() {
  if (watch_ != 0) {
    loop_.unwatch(watch_);
    watch_ = 0;
  }
  port_.reset();
  node_.clear();
}

IoResult<void> DeviceLink::write(std::span<const std::uint8_t> bytes) {
  if (!port_) return Unexpected{plain_error("port closed")};
  auto w = port_->write_all(bytes);
  if (!w && (is_device_gone(w.error().errno_value) || w.error().errno_value == ETIMEDOUT)) {
    reconnect_.defer_loss(w.error().message);
  }
  return w;
}

bool DeviceLink::apply_deferred_loss() {
  auto why = reconnect_.take_deferred_loss();
  if (!why) return false;
  lose(*why);
  return true;
}

void DeviceLink::on_port_event(IoEvents ev) {
  if (!port_) return;
  std::array<std::uint8_t, kReadBuffer> buf{};
  for (int i = 0; i < kReadsPerEvent; ++i) {
    const auto r = port_->read_some(buf);
    if (r.status == ReadResult::Status::data) {
      listener_.on_bytes(std::span<const std::uint8_t>(buf.data(), r.bytes));
      if (!port_) return;  // the listener's work closed the link
      continue;
    }
    if (r.status == ReadResult::Status::would_block) break;
    lose(r.status == ReadResult::Status::hangup
             ? (r.failure.message.empty() ? std::string("hang-up (read returned 0)")
                                          : r.failure.message)
             : r.failure.message);
    return;
  }
  if (ev.error() || (ev.hangup() && !ev.readable())) {
    lose(ev.error() ? "poll error on the port" : "hang-up on the port");
    return;
  }
  listener_.on_read_done();
}

void DeviceLink::lose(const std::string& why) {
  if (!port_) return;
  close_port();
  ++counters_.device_losses;
  listener_.on_lost(why);
  spdlog::warn("device {} lost: {}; reopening with back-off", path_, why);
  schedule_reopen(reconnect_.lost(device_node_of(path_)));
}

void DeviceLink::schedule_reopen(std::chrono::milliseconds delay) {
  using namespace std::chrono_literals;
  if (reopen_timer_ != 0) loop_.cancel_timer(reopen_timer_);
  auto t = loop_.add_timer(delay, 0ns, [this](std::uint64_t) {
    reopen_timer_ = 0;
    try_reopen();
  });
  reopen_timer_ = t ? t.value() : 0;
}

void DeviceLink::try_reopen() {
  if (port_ || closed_) return;
  auto p = open_(path_, baud_);
  std::string node = device_node_of(path_);
  if (!p) {
    ++counters_.open_failures;
    spdlog::debug("reopen failed: {}", p.error().message);
    schedule_reopen(reconnect_.attempt_failed(std::move(node)));
    return;
  }
  reconnect_.attempt_succeeded(std::move(node));
  if (reopen_timer_ != 0) {
    loop_.cancel_timer(reopen_timer_);
    reopen_timer_ = 0;
  }
  ++counters_.reconnects;
  spdlog::info("device {} is back (reconnect {})", path_, counters_.reconnects);
  install(std::move(p.value()));
}

void DeviceLink::check_path() {
  if (closed_) return;
  const auto c = reconnect_.check_path(port_ ? std::optional<std::string>(node_) : std::nullopt,
                                       device_node_of(path_));
  if (c.what == ReconnectSchedule::PathCheck::Do::lose) {
    lose(c.why);
  } else if (c.what == ReconnectSchedule::PathCheck::Do::attempt) {
    // The device came back (or the path names a new node): try now, not after the back-off.
    try_reopen();
  }
}

}  // namespace nightsky
