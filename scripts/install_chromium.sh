#!/usr/bin/env bash
# Debian's chromium, for scripts/page_check.py (the results pages in a real browser). Nothing here
# downloads a browser of its own; without root and apt this says what to install.
set -euo pipefail
if command -v chromium >/dev/null || command -v chromium-browser >/dev/null; then
    exit 0
fi
if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
    apt-get install -y -q chromium >/dev/null || { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }
else
    echo "install Debian's chromium package (sudo apt-get install chromium) for the page checks" >&2
    exit 1
fi
