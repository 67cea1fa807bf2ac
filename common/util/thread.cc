#include "common/util/thread.h"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>

namespace meshsense {
namespace {

std::mutex g_mutex;
ThreadFailureHandler g_handler;

void Report(const std::string& name, const std::string& what, bool fatal) {
  ThreadFailureHandler h;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    h = g_handler;
  }
  if (h) {
    h(name, what, fatal);
    return;
  }
  std::fprintf(stderr, "thread %s: uncaught exception: %s\n", name.c_str(), what.c_str());
  if (fatal) std::abort();
}

}  // namespace

void ReportThreadException(const std::string& thread, const std::string& what) {
  Report(thread, what, false);
}

void SetThreadFailureHandler(ThreadFailureHandler handler) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_handler = std::move(handler);
}

void RunGuarded(const std::string& name, ThreadPolicy policy, const std::function<void()>& body,
                const std::function<bool()>& stopping, double first_backoff_s) {
  double backoff_s = first_backoff_s;
  while (true) {
    std::string what;
    try {
      body();
      return;
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
      what = "an exception that is not a std::exception";
    }
    const bool fatal = policy == ThreadPolicy::kExit;
    Report(name, what, fatal);
    if (fatal) return;
    // Back off before running the body again, in short steps so a stopping owner is not held.
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(backoff_s);
    while (std::chrono::steady_clock::now() < until) {
      if (stopping && stopping()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // back-off, not a sync
    }
    if (stopping && stopping()) return;
    backoff_s = std::min(5.0, backoff_s * 2);
  }
}

std::thread StartThread(std::string name, ThreadPolicy policy, std::function<void()> body,
                        std::function<bool()> stopping) {
  return std::thread(
      [name = std::move(name), policy, body = std::move(body), stopping = std::move(stopping)] {
        pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
        RunGuarded(name, policy, body, stopping);
      });
}

}  // namespace meshsense
