#include "services/fusion/batch_worker.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <exception>

#include "common/util/thread.h"

namespace meshsense::fusion {

BatchWorker::BatchWorker(const estimation::BatchOptions& options, std::function<void()> on_result,
                         int nice_increment)
    : options_(options), on_result_(std::move(on_result)), nice_(nice_increment) {
  thread_ = StartThread(
      "fusion-batch", ThreadPolicy::kRestart, [this] { Run(); },
      [this] {
        std::lock_guard<std::mutex> lock(mutex_);
        return stop_;
      });
}

BatchWorker::~BatchWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void BatchWorker::Submit(std::vector<BatchJob>* jobs) {
  if (jobs->empty()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& j : *jobs) jobs_.push_back(std::move(j));
  }
  jobs->clear();
  cv_.notify_one();
}

void BatchWorker::TakeResults(std::vector<BatchResult>* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& r : results_) out->push_back(std::move(r));
  results_.clear();
}

size_t BatchWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return jobs_.size() + running_;
}

void BatchWorker::Run() {
  // Below the live path: on a small computer the loop thread must win the CPU.
  if (nice_ > 0) setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice_);
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
    if (stop_) return;
    BatchJob job = std::move(jobs_.front());
    jobs_.pop_front();
    ++running_;
    lock.unlock();

    const auto t0 = std::chrono::steady_clock::now();
    BatchResult r;
    r.emitter_id = job.emitter_id;
    r.late = job.late;
    r.newest_stamp_ns = job.newest_stamp_ns;
    try {
      Solve(job, &r);
    } catch (const std::exception& e) {
      // A failed solve is this job's, not the worker's: counted, the emitter keeps its last
      // estimate (kNumericalFailure is never published), the next job solves again.
      r.summary.status = estimation::Status::kNumericalFailure;
      r.summary.message = std::string("exception: ") + e.what();
      ReportThreadException("fusion-batch",
                            "emitter " + std::to_string(job.emitter_id) + ": " + e.what());
    }
    r.solve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    lock.lock();
    --running_;
    results_.push_back(std::move(r));
    lock.unlock();
    if (on_result_) on_result_();
    lock.lock();
  }
}

void BatchWorker::Solve(const BatchJob& job, BatchResult* r) {
  auto& smoother = smoothers_[job.emitter_id];
  bool first = false;
  if (!smoother) {
    smoother = std::make_unique<estimation::BatchSmoother>(options_);
    first = true;
  }
  // Moves when an earlier measurement arrives late (no search area), else the area's.
  if (job.prior_cov)
    smoother->SetPrior(job.prior_mean, *job.prior_cov);
  else
    smoother->SetPrior(job.prior_mean);
  for (const auto& m : job.added) smoother->Add(m);
  if (first && job.guess) smoother->SetInitialGuess(*job.guess);
  r->summary = smoother->Solve();
  r->measurements = smoother->size();
  r->residuals = static_cast<uint64_t>(std::max(0, r->summary.residuals));
}

}  // namespace meshsense::fusion
