#include "containers.h"

#include <signal.h>
#include <sys/types.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "common/netns/command.h"

namespace meshsense::mission {

namespace {
constexpr const char* kLabel = "meshsense.run";

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}
}  // namespace

std::vector<std::string> Podman() {
  // runc, not crun (crun refuses this machine's cgroup hierarchy); the events go to a file, not
  // to journald, which a container host without systemd does not have.
  return {"podman", "--runtime", "runc", "--events-backend", "file"};
}

Containers::Containers(std::string image, std::string tag, const std::string& conf_path)
    : image_(std::move(image)), tag_(std::move(tag)) {
  // No default sysctls and no default ulimits: the launcher runs inside the simulator's network
  // namespace, so runc takes that namespace for the host's and refuses podman's default
  // net.ipv4.ping_group_range in it; the default ulimits ask for more than a sandbox may grant.
  std::ofstream(conf_path) << "[containers]\ndefault_sysctls = []\ndefault_ulimits = []\n"
                              "[engine]\nruntime = \"runc\"\nevents_logger = \"file\"\n";
  setenv("CONTAINERS_CONF", conf_path.c_str(), 1);
}

Containers::~Containers() {
  const int n = RemoveAll();
  if (n > 0) spdlog::warn("removed {} containers left by this run", n);
}

std::string Containers::Unusable(const std::string& image) {
  auto v = netns::RunCommand({"podman", "--version"});
  if (v.exit_code != 0) return "podman is not installed (apt-get install podman runc)";
  if (netns::RunCommand({"runc", "--version"}).exit_code != 0)
    return "runc is not installed (apt-get install runc)";
  auto cmd = Podman();
  cmd.insert(cmd.end(), {"image", "exists", image});
  if (netns::RunCommand(cmd).exit_code != 0)
    return "no image " + image + " (build it: deploy/containers/make-image)";
  return "";
}

std::vector<std::string> Containers::RunPrefix(const ContainerRun& r) const {
  auto a = Podman();
  // Attached (no -d): the supervisor's child is this client, which proxies signals (SIGTERM at
  // stop) to the service and exits with its status. --replace: a container of the same name
  // left by a client that was itself killed is replaced, never duplicated. The ulimits replace
  // podman's defaults, which ask for more than a sandbox may grant. --sdnotify ignore: the
  // service's READY=1 goes to the launcher's socket (NOTIFY_SOCKET in a mounted directory), not
  // to podman.
  const std::vector<std::string> opts = {
      "run", "--rm", "--replace", "--name", r.name, "--hostname", r.name, "--label",
      std::string(kLabel) + "=" + tag_, "--pull", "never", "--network", "ns:" + r.netns, "--ulimit",
      "nofile=20000:20000", "--ulimit", "nproc=32768:32768", "--sdnotify", "ignore",
      "--stop-timeout", "5",
      // Pseudo-terminals (the sim's receivers and serial autopilots): one devpts instance for
      // every container, the host's (docs/containers.md, "Pseudo-terminals").
      "-v", "/dev/pts:/dev/pts",
      // Fast DDS data sharing: participants with the same host id (one node's services, and the
      // launcher with the sim) map each other's segments in /dev/shm; without one /dev/shm they
      // fail to match ("Failed to add Writer Proxy ... with data sharing") and nothing arrives.
      "-v", "/dev/shm:/dev/shm"};
  a.insert(a.end(), opts.begin(), opts.end());
  for (const auto& m : r.mounts) a.insert(a.end(), {"-v", m + ":" + m});
  for (const auto& m : r.read_only) a.insert(a.end(), {"-v", m + ":" + m + ":ro"});
  for (const auto& [k, v] : r.env) a.insert(a.end(), {"-e", k + "=" + v});
  a.push_back(image_);
  return a;
}

bool Containers::Kill(const std::string& name) const {
  auto a = Podman();
  a.insert(a.end(), {"kill", "--signal", "KILL", name});
  const auto r = netns::RunCommand(a);
  if (r.exit_code != 0) spdlog::warn("podman kill {}: {}", name, r.output);
  return r.exit_code == 0;
}

std::vector<std::string> Containers::Left() const {
  auto a = Podman();
  a.insert(a.end(), {"ps", "-a", "--filter", std::string("label=") + kLabel + "=" + tag_,
                     "--format", "{{.Names}}"});
  const auto r = netns::RunCommand(a);
  return r.exit_code == 0 ? Lines(r.output) : std::vector<std::string>{};
}

int Containers::RemoveAll() const {
  const auto left = Left();
  if (left.empty()) return 0;
  auto a = Podman();
  a.insert(a.end(), {"rm", "-f", "-t", "0"});
  a.insert(a.end(), left.begin(), left.end());
  const auto r = netns::RunCommand(a);
  if (r.exit_code != 0) spdlog::warn("podman rm: {}", r.output);
  return static_cast<int>(left.size());
}

void Containers::RemoveStale() {
  auto a = Podman();
  a.insert(a.end(), {"ps", "-a", "--filter", std::string("label=") + kLabel, "--format",
                     std::string("{{.Names}} {{index .Labels \"") + kLabel + "\"}}"});
  const auto r = netns::RunCommand(a);
  if (r.exit_code != 0) return;
  std::vector<std::string> stale;
  for (const auto& l : Lines(r.output)) {
    std::istringstream in(l);
    std::string name, tag;
    in >> name >> tag;
    // Tags are "ms<pid>", the launcher's pid, as the namespaces' (common/netns/mesh.h).
    if (tag.size() < 3 || tag.compare(0, 2, "ms") != 0) continue;
    const pid_t pid = static_cast<pid_t>(std::strtol(tag.c_str() + 2, nullptr, 10));
    if (pid > 0 && kill(pid, 0) != 0 && errno == ESRCH) stale.push_back(name);
  }
  if (stale.empty()) return;
  auto rm = Podman();
  rm.insert(rm.end(), {"rm", "-f", "-t", "0"});
  rm.insert(rm.end(), stale.begin(), stale.end());
  netns::RunCommand(rm);
  spdlog::info("removed {} containers of earlier runs", stale.size());
}

}  // namespace meshsense::mission
