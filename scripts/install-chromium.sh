#!/usr/bin/env bash
# Installs what the studio's browser tests drive: Debian's headless-capable Chromium (WebGL2
# through SwiftShader on machines without a GPU). Playwright for Python comes from PyPI through
# the Makefile; it is pointed at this Chromium, so `playwright install` (which downloads a
# browser from outside the package registries) is never run.
set -euo pipefail
for b in chromium chromium-browser; do
  if command -v "$b" >/dev/null 2>&1; then
    exit 0
  fi
done
if [ "$(id -u)" = 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "error: Chromium is missing and this user cannot install it; run: apt-get install chromium" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null
command -v chromium >/dev/null
