#!/usr/bin/env bash
# Installs what the GPU back end's tests run on where there is no GPU: Mesa's lavapipe, a CPU
# implementation of Vulkan (Debian's mesa-vulkan-drivers), and the Vulkan loader. A machine with
# a Vulkan driver of its own (any ICD file) is left as it is.
set -euo pipefail
if ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1 && ldconfig -p | grep -q 'libvulkan\.so\.1'; then
  exit 0
fi
if [ "$(id -u)" = 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "error: no Vulkan driver, and this user cannot install one; run: apt-get install mesa-vulkan-drivers libvulkan1" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers libvulkan1 >/dev/null
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null
