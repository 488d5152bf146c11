#!/usr/bin/env bash
# Runs the whole test suite. On a fresh Debian/Ubuntu machine it first installs Mesa's
# software Vulkan driver (llvmpipe), so that the GPU tests find an adapter even without a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || ! ldconfig -p | grep -q 'libvulkan.so.1 '; then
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

export CONETRACE_ASSETS="${CONETRACE_ASSETS:-$PWD/../shared/assets}"
cargo test --workspace "$@"
# Name the adapter the GPU tests ran on, in the log (they fail without one unless skipped).
cargo test -q --test differential names_the_adapter -- --nocapture 2>&1 | grep -E "GPU tests" || true
