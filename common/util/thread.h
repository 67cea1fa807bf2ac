#pragma once
/// Service threads that never let an exception reach std::terminate (docs/operations.md,
/// "Threads"). An exception escaping a thread's body is reported to the process's handler (a
/// service counts it as `thread_exceptions` and logs it) and then, by the thread's policy:
///   kRestart  the body runs again after a back-off (0.1 s, doubling to 5 s) unless `stopping()`
///             says the owner is shutting down: for workers whose state survives a failed step;
///   kExit     the handler is told it is fatal: the service stops and exits 1, so systemd (or the
///             mission's supervisor) restarts it: for threads whose failure leaves the service
///             unable to do its job (a reader of the serial port, the journal's sync).
/// Without a handler (tools, tests) the report goes to stderr and a fatal one aborts.

#include <functional>
#include <string>
#include <thread>

namespace meshsense {

enum class ThreadPolicy { kRestart, kExit };

/// thread: the name given to StartThread; what: the exception's message; fatal: kExit.
using ThreadFailureHandler =
    std::function<void(const std::string& thread, const std::string& what, bool fatal)>;

/// Installs the process's handler (ServiceMain's Service does); an empty one restores stderr.
void SetThreadFailureHandler(ThreadFailureHandler handler);

/// Reports an exception a thread caught itself and recovered from (a failed job): counted and
/// logged like a kRestart one.
void ReportThreadException(const std::string& thread, const std::string& what);

/// Starts `body` on a thread named `name` (also the OS thread name, cut to 15 characters).
std::thread StartThread(std::string name, ThreadPolicy policy, std::function<void()> body,
                        std::function<bool()> stopping = {});

/// Runs `body` under the thread's policy on the calling thread (what StartThread's thread runs);
/// returns when the body returns, when it failed under kExit, or when `stopping()` after a failure.
void RunGuarded(const std::string& name, ThreadPolicy policy, const std::function<void()>& body,
                const std::function<bool()>& stopping = {}, double first_backoff_s = 0.1);

}  // namespace meshsense
