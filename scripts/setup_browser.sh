#!/usr/bin/env bash
# Installs Debian's chromium and chromedriver for the page's browser test
# (tests/test_web_browser.py) when they are missing and this runs as root with apt-get.
# Never downloads a browser otherwise; without one the browser test is skipped (and says so).
set -euo pipefail
if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then
    exit 0
fi
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
    echo "the browser test needs chromium and chromedriver (Debian: chromium" \
         "chromium-driver); it is skipped without them" >&2
    exit 0
fi
if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        chromium chromium-driver >/dev/null; }; then
    echo "could not install chromium: the browser test is skipped" >&2
fi
