#!/usr/bin/env bash
# Configures and builds endoservo (Release, Ninja) into ${BUILD_DIR:-build}; extra arguments go
# to cmake's configure step.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
# BUILD_TARGETS="a b": only those (and what they need).
read -r -a targets <<< "${BUILD_TARGETS:-}"
cmake --build "$build_dir" -j "$(nproc)" ${targets[@]:+--target "${targets[@]}"}
