#!/usr/bin/env bash
# README command 1: install dependencies, build, run the demo on the embedded
# default (simulated test-seen scene 100). Extra arguments go to `ngf demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/clients/cpp/ngf demo "$@"
