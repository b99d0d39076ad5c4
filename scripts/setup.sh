#!/usr/bin/env bash
# Installs the Debian 12 packages ngf builds and runs with. Idempotent: packages
# already present are skipped by apt-get. Run as root (or with sudo available).
# `setup.sh --tools` also installs what the offline tools need (PyTorch for
# tools/train_graspness.py); the build, the tests and CI do not need it.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev
  libembree-dev
  libtbb-dev
  libabsl-dev
  libprotobuf-dev protobuf-compiler
  libgrpc++-dev protobuf-compiler-grpc
  openssl  # tests: the TLS test makes its own certificate
  python3-grpcio python3-grpc-tools  # tests: a client generated from the .proto alone
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-dnn-dev
  nlohmann-json3-dev  # the JSON parser (objects.json, configs)
  libtinyxml2-dev     # the XML parser (GraspNet annotations)
  libgtest-dev libgmock-dev
  clang-14 libclang-rt-14-dev  # tests: the libFuzzer targets (scripts/fuzz.sh)
  qemu-user  # tests: the default build on emulated older CPUs (no AVX, no AVX-512)
  libbenchmark-dev
)

if [ "${1:-}" = "--tools" ]; then
  PACKAGES+=(python3-torch python3-numpy)  # tools/train_graspness.py (CPU training, ONNX export)
  PACKAGES+=(python3-matplotlib)  # tools/plot_episodes.py (the benchmark figures)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
