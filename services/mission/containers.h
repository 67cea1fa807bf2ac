#pragma once
// Every process of a mission in a container of its own (docs/containers.md): `meshsense-mission
// run|soak --containers IMAGE`. The node's network namespace stays the launcher's (the emulated
// mesh: routes, per-link drops, faults), so a container's restart never takes its node's network
// with it; each container joins it (`podman run --network ns:/run/netns/<node>`) and has its own
// PID, mount, IPC and UTS namespaces and the image's file system. Podman runs with runc and
// explicit ulimits, the two settings this kind of machine needs.

#include <string>
#include <vector>

namespace meshsense::mission {

struct ContainerRun {
  std::string name;                    ///< container name (unique on the machine)
  std::string netns;                   ///< path of the network namespace to join
  std::vector<std::string> mounts;     ///< host paths bind-mounted at the same path (read-write)
  std::vector<std::string> read_only;  ///< the same, read-only
  std::vector<std::pair<std::string, std::string>> env;
};

class Containers {
 public:
  /// `image` is a local image (no registry is asked: --pull never); `tag` labels every container
  /// of this run (meshsense.run=<tag>) so that they can be found and removed. Writes podman's
  /// configuration for this run to `conf_path` and points CONTAINERS_CONF at it.
  Containers(std::string image, std::string tag, const std::string& conf_path);
  ~Containers();  ///< removes every container of this run still present

  /// Empty if podman, runc and the image are usable here; otherwise why not.
  static std::string Unusable(const std::string& image);
  /// argv that runs `program...` in a new container, attached (the supervisor's child is the
  /// podman client: it forwards SIGTERM to the service and exits with the service's status).
  std::vector<std::string> RunPrefix(const ContainerRun& r) const;
  /// SIGKILL to the container's processes by the engine (a container kill, not the client's).
  bool Kill(const std::string& name) const;
  /// Removes (force) every container of this run; returns how many were left.
  int RemoveAll() const;
  /// Containers of this run that exist now (running or not).
  std::vector<std::string> Left() const;
  /// Removes containers of earlier runs whose launcher (pid in their tag) no longer exists.
  static void RemoveStale();

  const std::string& image() const { return image_; }
  const std::string& tag() const { return tag_; }

 private:
  std::string image_, tag_;
};

/// The podman command with the options this machine needs before any subcommand.
std::vector<std::string> Podman();

}  // namespace meshsense::mission
