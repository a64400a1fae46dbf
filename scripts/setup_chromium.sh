#!/usr/bin/env bash
# Headless Chromium for the dashboard's browser tests (driven by playwright with executable_path).
# Playwright's own browser download needs a CDN this machine cannot reach; Debian's chromium package
# comes from the machine's own apt mirror. Idempotent: prints the browser's path.
set -euo pipefail
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }
for b in chromium chromium-browser google-chrome; do
  if command -v "$b" >/dev/null 2>&1; then command -v "$b"; exit 0; fi
done
echo "[setup] installing chromium from the Debian mirror (~20 s)" >&2
as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null 2>&1 || {
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
}
command -v chromium
