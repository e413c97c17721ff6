#!/usr/bin/env bash
# Browser check of an HTML report (issue 17): opens REPORT_DIR/index.html in headless Chromium at a
# laptop and a phone window size, saves a screenshot of each, and fails on a console error, an
# image that did not load, a request to anything but a local file, a local link to a missing file,
# or a page wider than the phone's window.
#
#   .ci/browser-check.sh REPORT_DIR [SCREENSHOT_DIR]
#
# Installs Debian's chromium when it is missing (apt-get, as root). Needs python3 (standard
# library only: .ci/browser_check.py speaks the DevTools protocol over a WebSocket itself).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
report="${1:?usage: .ci/browser-check.sh REPORT_DIR [SCREENSHOT_DIR]}"
shots="${2:-$report/screenshots}"
test -s "$report/index.html" || { echo "browser-check: $report/index.html is missing or empty" >&2; exit 1; }
start=$(date +%s)
browser=""
for b in chromium chromium-browser google-chrome; do
    if command -v "$b" >/dev/null 2>&1; then browser="$(command -v "$b")"; break; fi
done
if [ -z "$browser" ]; then
    if [ "$(id -u)" != 0 ]; then
        echo "browser-check: chromium is missing and installing it needs root (apt-get install chromium)" >&2
        exit 1
    fi
    echo "browser-check: installing Debian's chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq chromium >/dev/null
    browser="$(command -v chromium)"
fi
echo "browser-check: $("$browser" --version 2>/dev/null || echo "$browser") (ready after $(( $(date +%s) - start )) s)"
mkdir -p "$shots"
python3 "$here/browser_check.py" "$browser" "$report/index.html" "$shots"
echo "browser-check: done in $(( $(date +%s) - start )) s"
