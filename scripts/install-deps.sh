#!/usr/bin/env bash
# Installs the Debian packages toho-vk builds, tests and runs with. Idempotent: when every
# package is already there it only runs dpkg-query and returns in well under a second.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools spirv-tools
  libglm-dev libeigen3-dev nlohmann-json3-dev googletest libgtest-dev
  clang libclang-rt-dev clang-format
  libzip-dev libassimp-dev libssl-dev
  python3 python3-numpy python3-torch libopenblas0-pthread
  python3-dev pybind11-dev python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
