#pragma once
/// Runs the Ceres batch smoother (common/estimation/batch.h) of every emitter on a worker thread
/// at low priority, so that a solve never holds up the live path; results go back to the service
/// loop through a callback (a Notifier). One smoother per emitter, fed incrementally.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "common/estimation/batch.h"
#include "services/fusion/fusion_core.h"

namespace meshsense::fusion {

struct BatchResult {
  uint32_t emitter_id = 0;
  estimation::BatchSummary summary;
  uint64_t measurements = 0;  ///< measurements in the solve
  uint64_t residuals = 0;     ///< measurements or summary cells (batch.h)
  uint64_t late = 0;
  int64_t newest_stamp_ns = 0;
  double solve_s = 0;  ///< wall time of the solve [s]
};

class BatchWorker {
 public:
  /// `on_result` runs on the worker thread after each result is queued (keep it to a Notify).
  BatchWorker(const estimation::BatchOptions& options, std::function<void()> on_result,
              int nice_increment = 10);
  ~BatchWorker();
  BatchWorker(const BatchWorker&) = delete;
  BatchWorker& operator=(const BatchWorker&) = delete;

  void Submit(std::vector<BatchJob>* jobs);
  /// Moves finished results into `out` (loop thread).
  void TakeResults(std::vector<BatchResult>* out);
  /// Jobs queued or running.
  size_t busy() const;

 private:
  void Run();

  estimation::BatchOptions options_;
  std::function<void()> on_result_;
  int nice_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<BatchJob> jobs_;
  std::vector<BatchResult> results_;
  size_t running_ = 0;
  bool stop_ = false;
  std::map<uint32_t, std::unique_ptr<estimation::BatchSmoother>> smoothers_;  // worker only
  void Solve(const BatchJob& job, BatchResult* r);  // on the worker thread
  std::thread thread_;
};

}  // namespace meshsense::fusion
