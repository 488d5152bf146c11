#!/usr/bin/env bash
# Runs the whole test suite. On a fresh Debian/Ubuntu machine it first installs Mesa's
# software Vulkan driver (llvmpipe), so that the GPU tests find an adapter even without a GPU.
# CONETRACE_SKIP_GPU_TESTS=1 leaves the GPU tests (named `gpu_…`) out on purpose and counts
# them in the summary; they never report `ok` without running.
set -euo pipefail
cd "$(dirname "$0")/.."

skip_gpu=0
[ "${CONETRACE_SKIP_GPU_TESTS:-}" = "1" ] && skip_gpu=1

if [ "$skip_gpu" = 0 ] && { ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || ! ldconfig -p | grep 'libvulkan.so.1 ' >/dev/null; }; then
  if command -v apt-get >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    echo "installing Mesa's software Vulkan driver (mesa-vulkan-drivers, libvulkan1)"
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
  else
    echo "warning: no apt-get; install a Vulkan driver yourself (see README)" >&2
  fi
fi

# The window test (tests/view.rs) opens `conetrace view` under a virtual X server; winit
# loads the X11 client libraries it needs at run time (keyboard, cursor, input).
x11_libs="libX11-xcb.so.1 libxkbcommon-x11.so.0 libXcursor.so.1 libXi.so.6"
missing_x11() {
  command -v xvfb-run >/dev/null 2>&1 || return 0
  for lib in $x11_libs; do ldconfig -p | grep "$lib" >/dev/null || return 0; done
  return 1
}
if [ "$skip_gpu" = 0 ] && missing_x11 && command -v apt-get >/dev/null 2>&1; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "installing a virtual X server for the window test (xvfb, xauth, X11 client libraries)"
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb xauth \
    libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxi6 >/dev/null
fi

export CONETRACE_ASSETS="${CONETRACE_ASSETS:-$PWD/../shared/assets}"
if [ "$skip_gpu" = 1 ]; then
  skipped=$(cargo test --workspace "$@" -- --list 2>/dev/null | grep -cE '(^|::)gpu_[a-z0-9_]*: test$' || true)
  cargo test --workspace "$@" -- --skip gpu_
  echo "GPU tests: ${skipped} skipped on purpose (CONETRACE_SKIP_GPU_TESTS=1); run without it to include them"
else
  cargo test --workspace "$@"
  # Name the adapter the GPU tests ran on, in the log.
  cargo test -q --test differential gpu_names_the_adapter -- --nocapture 2>&1 | grep -E "GPU tests run on" || true
fi
