#!/usr/bin/env bash
# Installs Debian's Chromium for the browser tests of the web page (Playwright drives
# it; Playwright's own browser download does not work on a closed network). As root
# only: otherwise it says how, and the browser tests are skipped (outside CI).
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" != 0 ]; then
    echo "note: chromium is not installed; the browser tests will be skipped" \
         "(install it with: sudo apt-get install chromium)" >&2
    exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get install -y --no-install-recommends chromium >/dev/null \
    || { apt-get update >/dev/null && apt-get install -y --no-install-recommends chromium >/dev/null; }
