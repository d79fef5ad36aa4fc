#!/usr/bin/env bash
# Installs every Debian 12 package palm needs to build, test, run and plot.
# Idempotent: when every package is already installed it changes nothing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  cyclonedds-dev cyclonedds-tools
  libeigen3-dev libnlopt-dev libnlopt-cxx-dev libtinyxml2-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev libzstd-dev zlib1g-dev libwebsocketpp-dev libasio-dev
  clang-14 libclang-rt-14-dev clang-format-14 pyflakes3
  python3 python3-matplotlib python3-numpy python3-yaml python3-zstandard
  iproute2 procps
  openssl libssl-dev  # DDS-Security: deploy/security/make_pki.sh, palm's check of the files
  chromium  # palm's page in a headless browser (tests/mcap/page_test.py, with playwright-core)
  dpkg-dev systemd  # the Debian package (cpack -G DEB: dpkg-shlibdeps), systemd-analyze verify
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

# The tests' third-party clients (npm registry, versions pinned in tests/mcap/package-lock.json):
# the official MCAP library, Foxglove's omgidl parser and CDR reader, and its WebSocket protocol
# client, and playwright-core (drives Debian's chromium for palm's page); without Node.js those
# tests are skipped. Installed again when the lock file is newer than the installed tree.
mcap_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/../tests/mcap" && pwd)"
if command -v npm > /dev/null &&
   { [ ! -f "$mcap_dir/node_modules/.package-lock.json" ] ||
     [ "$mcap_dir/package-lock.json" -nt "$mcap_dir/node_modules/.package-lock.json" ]; }; then
  (cd "$mcap_dir" && npm ci --no-audit --no-fund) ||
    echo "install-deps: npm ci in tests/mcap failed: the MCAP and Foxglove tests will be skipped"
fi
