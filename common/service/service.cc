#include "common/service/service.h"

#include <pthread.h>
#include <signal.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include <spdlog/spdlog.h>

#include "common/dds/endpoint.h"
#include "common/dds/sim_clock.h"
#include "common/util/log.h"
#include "common/util/thread.h"

namespace meshsense {

namespace {

const char* const kServiceSections[] = {"ingest",  "fusion",    "planner", "linkmon", "record",
                                        "replay",  "gateway",   "sim",     "mission", "probe",
                                        "console", "discovery", "node"};

uint64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace

Service::Service(const ServiceSpec& spec, Config config, uint32_t node_id, std::string config_file)
    : spec_(spec),
      config_(std::move(config)),
      section_(config_.Section(spec.name)),
      node_id_(node_id),
      config_file_(std::move(config_file)) {
  config_.Get<uint32_t>("node_id", 0);
  config_.Get<std::string>("log_level", "info");
  for (const char* s : kServiceSections)
    if (spec_.name != s) config_.Skip(s);
  health_period_s_ = config_.GetInRange<double>("health_period_s", 1.0, 0.05, 60.0);
  check_identity_ = config_.Get<bool>("check_identity", true);
  for (int64_t v : config_.GetList<int64_t>("vehicles", {})) {
    if (v < 1 || v > limits_.max_vehicle_id)
      config_.Fail("vehicles",
                   "vehicle ids must be in [1, " + std::to_string(limits_.max_vehicle_id) + "]");
    limits_.vehicles.push_back(static_cast<uint32_t>(v));
  }
  const std::string clock = config_.GetChoice("clock", "system", {"system", "sim"});
  auto dds_options = dds::DdsOptions::FromConfig(config_.Section("dds"));
  dds_options.name = "meshsense-" + spec_.name + "-" + std::to_string(node_id_);
  dds_options.node_id = node_id_;
  if (spec_.dds) participant_ = std::make_unique<dds::Participant>(dds_options);
  if (clock == "sim") {
    if (!participant_) config_.Fail("clock", "'sim' needs DDS");
    clock_ = std::make_unique<dds::SimClockFollower>(*participant_);
  } else {
    clock_ = std::make_unique<SystemClock>();
  }
  started_steady_ns_ = SteadyNowNs();
  health_.Counter("thread_exceptions");
  // Every service thread started with StartThread reports here (common/util/thread.h).
  SetThreadFailureHandler([this](const std::string& thread, const std::string& what, bool fatal) {
    health_.Reject("thread_exceptions",
                   "thread " + thread + ": " + what + (fatal ? "" : " (restarting it)"));
    if (fatal) Fail("thread " + thread + " failed: " + what);
  });
}

Service::~Service() {
  health_stop_.store(true);
  if (health_thread_.joinable()) health_thread_.join();
  SetThreadFailureHandler({});
}

void Service::Fail(const std::string& why) {
  if (!failed_.exchange(true)) spdlog::critical("{}: stopping with exit status 1", why);
  health_.SetState(msg::STATE_STOPPING, why.substr(0, 127));
  loop_.Stop();
}

dds::Participant& Service::participant() {
  if (!participant_) throw std::logic_error("service " + spec_.name + " has no DDS participant");
  return *participant_;
}

bool Service::Entitled(uint32_t writer_node, uint32_t entitled, const char* topic) {
  if (!check_identity_ || writer_node == entitled) return true;
  health_.Reject("rejected_foreign",
                 std::string(topic) + " for node " + std::to_string(entitled) + " from a writer " +
                     (writer_node == dds::kNoNode ? std::string("of no known node")
                                                  : "of node " + std::to_string(writer_node)) +
                     ": dropped");
  return false;
}

bool Service::WaitForClock(double timeout_s) {
  const int64_t deadline = SteadyNowNs() + static_cast<int64_t>(timeout_s * 1e9);
  while (!clock_->Valid()) {
    if (loop_.stopping() || SteadyNowNs() > deadline) return false;
    usleep(10'000);
  }
  return true;
}

void Service::Start() {
  if (health_.state() == msg::STATE_STARTING) health_.SetState(msg::STATE_OK);
  if (sd_watchdog_enabled(0, &watchdog_usec_) <= 0) watchdog_usec_ = 0;
  health_thread_ = StartThread(
      "health", ThreadPolicy::kRestart, [this] { HealthThread(); },
      [this] { return health_stop_.load(); });
  sd_notify(0, "READY=1\nSTATUS=running");
  spdlog::info("meshsense-{} {} started (node {}, config {})", spec_.name, MESHSENSE_VERSION,
               node_id_, config_file_.empty() ? "<defaults>" : config_file_);
}

void Service::RunLoop() {
  loop_.Run();
  health_.SetState(msg::STATE_STOPPING);
  sd_notify(0, "STOPPING=1");
}

void Service::HealthThread() {
  std::unique_ptr<dds::Writer<msg::ServiceHealth>> writer;
  if (participant_) writer = std::make_unique<dds::Writer<msg::ServiceHealth>>(*participant_);
  const int64_t period_ns = static_cast<int64_t>(health_period_s_ * 1e9);
  const int64_t watchdog_ns = static_cast<int64_t>(watchdog_usec_) * 1000;
  int64_t next_health = SteadyNowNs();
  int64_t next_watchdog = SteadyNowNs();
  msg::ServiceHealth h;
  h.node_id(node_id_);
  h.service(spec_.name);
  h.pid(static_cast<uint32_t>(getpid()));
  while (!health_stop_.load()) {
    const int64_t now = SteadyNowNs();
    if (watchdog_ns > 0 && now >= next_watchdog) {
      // Feed the watchdog only while the loop is alive.
      if (now - loop_.last_iteration_ns() < watchdog_ns / 2 || loop_.last_iteration_ns() == 0)
        sd_notify(0, "WATCHDOG=1");
      next_watchdog = now + watchdog_ns / 4;
    }
    if (writer && now >= next_health) {
      h.stamp_ns(clock_->Valid() ? clock_->NowNs() : WallNowNs());
      h.state(health_.state());
      h.detail(health_.detail().substr(0, 127));
      h.uptime_s(static_cast<double>(now - started_steady_ns_) * 1e-9);
      h.rss_bytes(ResidentBytes());
      // Remote DDS participants this one knows (how far discovery got, docs/operations.md).
      if (participant_) health_.Set("dds_participants", participant_->Participants());
      {
        std::lock_guard<std::mutex> lock(gauges_mutex_);
        for (const auto& g : gauges_) g(health_);
      }
      health_.FillCounters(&h);
      writer->Write(h);
      next_health += period_ns;
      if (next_health < now) next_health = now + period_ns;
    }
    usleep(20'000);
  }
}

int ServiceMain(int argc, char** argv, const ServiceSpec& spec,
                const std::function<std::unique_ptr<Node>(Service&)>& make_node) {
  // Block the stop signals in every thread (DDS threads inherit the mask); one thread waits on
  // them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const std::string program = "meshsense-" + spec.name;
  CLI::App app{spec.summary, program};
  std::string config_file;
  int64_t node_id_flag = -1;
  bool version = false;
  app.add_option("--config", config_file, "YAML configuration file")->check(CLI::ExistingFile);
  app.add_option("--node-id", node_id_flag, "node id (0 = ground station, n = aircraft n)")
      ->check(CLI::Range(0, 1000000));
  app.add_flag("--version", version, "print the version and exit");
  if (spec.flags) spec.flags(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (version) {
    std::cout << program << " " << MESHSENSE_VERSION << "\n";
    return 0;
  }

  std::unique_ptr<Service> service;
  std::unique_ptr<Node> node;
  std::atomic<bool> done{false};
  std::thread signal_thread;
  int rc = 0;
  try {
    Config config = config_file.empty() ? Config::Empty() : Config::Load(config_file);
    const uint32_t node_id = node_id_flag >= 0 ? static_cast<uint32_t>(node_id_flag)
                                               : config.Get<uint32_t>("node_id", 0);
    std::string level = config.GetChoice(
        "log_level", "info", {"trace", "debug", "info", "warn", "error", "critical", "off"});
    SetupLogging(spec.name, node_id, level);
    service = std::make_unique<Service>(spec, std::move(config), node_id, config_file);
    Service* s = service.get();
    signal_thread = std::thread([s, &done, &stop_signals, program] {
      int count = 0;
      while (!done.load()) {
        timespec timeout{0, 100'000'000};
        int sig = sigtimedwait(&stop_signals, nullptr, &timeout);
        if (sig <= 0) continue;
        if (++count > 1) {
          std::fprintf(stderr, "%s: second signal %d, exiting now\n", program.c_str(), sig);
          std::_Exit(128 + sig);
        }
        spdlog::info("signal {}: stopping", sig);
        s->Stop();
      }
    });
    node = make_node(*service);
    service->config().Finish();
    service->Start();
    service->RunLoop();
    if (node) node->Shutdown();
    // The node owns the readers the loop watches: detach them before the node goes.
    service->loop().DetachAll();
    if (service->failed()) rc = 1;
  } catch (const ConfigError& e) {
    std::cerr << program << ": " << e.what() << std::endl;
    rc = 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << std::endl;
    rc = 1;
  }
  if (service) {
    service->loop().DetachAll();
    service->DropGauges();  // a gauge that outlived its node was a use after free (a crash on stop)
  }
  node.reset();
  done.store(true);
  if (signal_thread.joinable()) signal_thread.join();
  service.reset();
  if (rc == 0) spdlog::info("{} stopped", program);
  return rc;
}

}  // namespace meshsense
