#!/usr/bin/env bash
# Install headless Chromium and its WebDriver from Debian for the browser tests
# (tests/test_browser.py).  Idempotent and quiet: does nothing when /usr/bin/chromium
# exists.  Needs root (or passwordless sudo) the first time.
set -euo pipefail

if [ -x /usr/bin/chromium ]; then
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    SUDO=()
elif command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo -n)
else
    echo "install-browser.sh: /usr/bin/chromium is missing and we are not root (no sudo)" >&2
    exit 1
fi

export DEBIAN_FRONTEND=noninteractive
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! { "${SUDO[@]}" apt-get update -qq && \
       "${SUDO[@]}" apt-get install -y -qq --no-install-recommends chromium chromium-driver; } >"$log" 2>&1; then
    echo "install-browser.sh: apt-get failed; its output:" >&2
    cat "$log" >&2
    exit 1
fi
if [ ! -x /usr/bin/chromium ]; then
    echo "install-browser.sh: apt-get succeeded but /usr/bin/chromium is still missing" >&2
    exit 1
fi
