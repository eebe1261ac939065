#include "nightsky/daemon/worker_thread.hpp"

#include <pthread.h>
#include <signal.h>

#include <system_error>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

IoResult<std::thread> start_worker_thread(std::function<void()> body, const std::string& what) {
  sigset_t all, old;
  ::sigfillset(&all);
  if (const int e = ::pthread_sigmask(SIG_SETMASK, &all, &old); e != 0) {
    return Unexpected{os_error(e, "pthread_sigmask")};
  }
  int err = 0;
  std::thread t;
  try {
    t = std::thread(std::move(body));
  } catch (const std::system_error& e) {
    err = e.code().value();
  }
  ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
  if (err != 0) return Unexpected{os_error(err, "cannot start " + what)};
  return t;
}

}  // namespace nightsky
