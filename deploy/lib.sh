# Shared by ./deploy/demo and ./deploy/test: install what is missing from Debian's archive,
# configure and build (Release) in build/. Sourced, not run.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${MESHSENSE_BUILD_DIR:-$ROOT/build}

# Debian packages the project needs, and why (README.md has the same list).
MESHSENSE_PACKAGES=(
  build-essential cmake ninja-build pkg-config git   # toolchain
  libfastrtps-dev libfastcdr-dev fastddsgen  # DDS middleware, IDL generator
  libeigen3-dev libceres-dev                         # linear algebra, batch least squares
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev  # config, CLI, logging, JSON
  libsystemd-dev systemd                             # sd_notify; systemd-analyze for unit checks
  libgtest-dev libgmock-dev libbenchmark-dev         # tests and benchmarks
  libpagmo-dev                                       # optimiser peers for meshsense-lab optimizers
  python3 python3-numpy python3-scipy python3-matplotlib  # benchmark peer (scipy) and report pictures
  iproute2 nftables util-linux procps iputils-ping   # emulated mesh (namespaces, drops), unshare, ping
  openssl                                            # DDS Security certificates
  clang-format clang libclang-rt-14-dev              # format check, libFuzzer
  nodejs npm                                         # independent MAVLink and MCAP readers for interop tests
  libcpp-httplib-dev                                 # meshsense-console's HTTP server (server-sent events)
  chromium chromium-driver python3-selenium          # the console's test in a real (headless) browser
  cyclonedds-dev cyclonedds-tools                    # an outside DDS implementation and its idlc (DDS interop tests)
  libzstd-dev                                        # MCAP chunk compression (meshsense-record)
  libgeographiclib-dev                               # WGS-84 geodesy of the local frame (common/protocol)
  podman runc podman-compose                         # the container soak and compose deployment (docs/containers.md)
)

log() { echo "[meshsense] $*" >&2; }

ensure_packages() {
  local missing=()
  for p in "${MESHSENSE_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  # nodejs may come from another archive on this machine's image: accept any working node/npm.
  if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; then
    local keep=()
    for p in "${missing[@]}"; do [[ "$p" == nodejs || "$p" == npm ]] || keep+=("$p"); done
    missing=("${keep[@]+"${keep[@]}"}")
  fi
  if [ ${#missing[@]} -eq 0 ]; then return 0; fi
  log "installing missing Debian packages: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    log "not root: install them with: sudo apt-get install -y ${missing[*]}"
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
}

ensure_npm_packages() {
  # node-mavlink: the independent MAVLink 2 implementation the interop tests compare against;
  # @mcap/* and @foxglove/omgidl-*: the MCAP readers and IDL decoder Foxglove uses.
  local dir="$ROOT/tests/interop"
  [ -f "$dir/package.json" ] || return 0
  if [ ! -d "$dir/node_modules/node-mavlink" ] || [ ! -d "$dir/node_modules/@mcap/core" ] ||
    [ ! -d "$dir/node_modules/@foxglove/omgidl-serialization" ]; then
    log "installing npm packages for the interop tests"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null 2>&1 ||
      npm install --no-audit --no-fund --loglevel=error >/dev/null)
  fi
}

build() {
  local jobs
  jobs=$(nproc)
  if [ ! -f "$BUILD/build.ninja" ]; then
    log "configuring (Release) in $BUILD"
    cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  log "building"
  cmake --build "$BUILD" -j "$jobs"
}
