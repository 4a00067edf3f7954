#!/usr/bin/env bash
# Installs every Debian (bookworm) package that dnfkit needs to build, test
# and benchmark. Idempotent: prints nothing when everything is present.
# python3-scipy/-numpy/-mne are test-time only (golden vectors); the library
# and tools never use Python. pybind11 builds the optional Python bindings
# (python/), python3-pytest runs their tests.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libfftw3-dev libeigen3-dev libsleef-dev libsndfile1-dev libedf-dev libtomlplusplus-dev
  # the reference XDF reader the tests check dnfkit's against (tests/python/test_xdf.py)
  libxdf-dev
  libcli11-dev nlohmann-json3-dev libboost-dev libbluetooth-dev libplplot-dev plplot-driver-cairo
  libgtest-dev libgmock-dev libbenchmark-dev
  # clang with libFuzzer and its sanitizer runtimes (libclang-rt is only a
  # recommendation of clang-14): the fuzz targets, tests/fuzz/
  clang-14 libclang-rt-14-dev
  python3 python3-numpy python3-scipy python3-mne
  # the documentation's figures (docs/make_figures.py, the ctest docs_figures)
  python3-matplotlib
  # the Python bindings (python/) and their tests (tests/python/)
  python3-dev pybind11-dev python3-pybind11 python3-pytest
  # `ip`, to bring up lo in the network namespace of each liblsl
  # interoperability test (tests/lsl/interop.py; unshare is util-linux's)
  iproute2
  # dnfkitd's live view ([web]): Debian's dygraphs, which the daemon serves;
  # the browser test drives Debian's chromium (tests/daemon/web_view.py)
  libjs-dygraphs chromium chromium-driver python3-selenium
  # `dnfkit bids` on a cluster (python/dnfkit/bids.py: Dask's distributed),
  # and the BIDS path check of its tests (tests/tools/bids_cli.sh)
  python3-distributed python3-bids-validator
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=()
[ "$(id -u)" -eq 0 ] || sudo=(sudo)
echo "install-deps: installing ${missing[*]}"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
