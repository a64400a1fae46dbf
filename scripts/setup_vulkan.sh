#!/usr/bin/env bash
# Software Vulkan (Mesa lavapipe) for SAPIEN rendering on CPU-only machines.
#
# Debian 12's stock lavapipe (Mesa 22.3) cannot create SAPIEN's device; Mesa >= 24 can. Where the
# stock Mesa is too old we fetch Mesa 25 from the *same* Debian mirror the machine already uses
# (read from its apt sources; no host name lives in this repo), from its `<codename>-backports`
# suite, and unpack it into the project cache (never into /). Idempotent: a second run only
# prints the environment file.
#
# Output: $PCD_CACHE/vulkan/env.sh, which exports VK_ICD_FILENAMES and LD_LIBRARY_PATH.
set -euo pipefail
CACHE=${PCD_CACHE:-"$(cd "$(dirname "$0")/.." && pwd)/.cache"}
VK="$CACHE/vulkan"
ENV_FILE="$VK/env.sh"
mkdir -p "$VK"

if [ -s "$ENV_FILE" ]; then
  echo "$ENV_FILE"; exit 0
fi

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

# The Vulkan loader and the stock drivers (their dependencies, e.g. libLLVM, serve the backport too).
if ! ldconfig -p | grep -q libvulkan.so.1 || ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
fi

stock_mesa=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || echo 0)
stock_major=${stock_mesa%%.*}; stock_major=${stock_major##*:}
if [ "${stock_major:-0}" -ge 24 ]; then
  icd=$(ls /usr/share/vulkan/icd.d/lvp_icd*.json | head -n1)
  printf 'export VK_ICD_FILENAMES=%q\n' "$icd" > "$ENV_FILE"
  echo "$ENV_FILE"; exit 0
fi

# Mirror and codename from the machine's own apt configuration.
. /etc/os-release
codename=${VERSION_CODENAME:?no VERSION_CODENAME in /etc/os-release}
mirror=$( { cat /etc/apt/sources.list.d/*.sources /etc/apt/sources.list 2>/dev/null || true; } \
          | awk '/^URIs:/ {print $2} /^deb / {print ($2 ~ /^\[/ ? $3 : $2)}' \
          | grep -v -- '-security' | head -n1 || true)
[ -n "$mirror" ] || { echo "setup_vulkan: no Debian mirror found in /etc/apt sources" >&2; exit 1; }

APT="$VK/apt"
mkdir -p "$APT/lists/partial" "$APT/archives/partial" "$VK/debs"
echo "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $mirror $codename-backports main" \
  > "$APT/sources.list"
opts=(-o "Dir::Etc::SourceList=$APT/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
      -o "Dir::State::Lists=$APT/lists" -o "Dir::Cache::Archives=$APT/archives"
      -o "APT::Get::List-Cleanup=0")
apt-get "${opts[@]}" update -qq
(cd "$VK/debs" && apt-get "${opts[@]}" download -qq \
   "mesa-vulkan-drivers/$codename-backports" "libdrm2/$codename-backports" \
   "libdrm-amdgpu1/$codename-backports")
ROOT="$VK/root"
rm -rf "$ROOT"; mkdir -p "$ROOT"
for deb in "$VK"/debs/*.deb; do dpkg -x "$deb" "$ROOT"; done

icd=$(ls "$ROOT"/usr/share/vulkan/icd.d/lvp_icd*.json | head -n1)
lib="$ROOT/usr/lib/x86_64-linux-gnu"
python3 - "$icd" "$lib" <<'PY'
import json, os, sys
icd, lib = sys.argv[1:]
data = json.load(open(icd))
data["ICD"]["library_path"] = os.path.join(lib, os.path.basename(data["ICD"]["library_path"]))
json.dump(data, open(icd, "w"), indent=2)
PY
{
  printf 'export VK_ICD_FILENAMES=%q\n' "$icd"
  printf 'export LD_LIBRARY_PATH=%q${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}\n' "$lib"
} > "$ENV_FILE"
echo "$ENV_FILE"
