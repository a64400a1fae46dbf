#!/usr/bin/env bash
# One-time (idempotent) set-up: .venv with all dependencies, software Vulkan, cache folders.
# A second run takes about a second: it compares a stamp of the requirement files and exits.
# Prints the path of the environment file that scripts/env.sh sources.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
export PCD_CACHE="${PCD_CACHE:-$ROOT/.cache}"
mkdir -p "$PCD_CACHE"
PY=${PYTHON:-python3}
VENV="$ROOT/.venv"
STAMP="$VENV/.pcd-setup-stamp"
want=$(cat requirements/bootstrap.txt requirements/runtime.txt requirements/nodeps.txt requirements/openpi-client.txt \
  requirements/lerobot.txt pyproject.toml scripts/setup.sh | sha256sum | cut -c1-16)

bash scripts/setup_vulkan.sh >/dev/null
# Headless Chromium for the dashboard's browser tests; without it those tests are skipped (and say so).
bash scripts/setup_chromium.sh >/dev/null || echo "[setup] no chromium: the dashboard browser tests will be skipped" >&2

# The project's own modules compiled too (each run: about a second, only what changed), for the processes that
# cannot write bytecode themselves (PYTHONDONTWRITEBYTECODE): ~0.6 s less start-up for each (BENCHMARKS.md)
compile_project() { "$VENV/bin/python" -m compileall -q orchestrator workers dashboards tests >/dev/null || true; }

if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ] && [ -x "$VENV/bin/python" ]; then
  compile_project
  exit 0
fi

# A venv whose packages were installed before uv was asked to compile them (it compiles only what it installs) is
# compiled once, here; a new venv's installs compile as they go (pip's and uv's alike).
compiled_once() {  # VENV
  [ -f "$1/.pcd-bytecode" ] && return 0
  "$1/bin/python" -m compileall -q -j 0 "$("$1/bin/python" -c 'import sysconfig; print(sysconfig.get_path("purelib"))')" \
    >/dev/null 2>&1 || true  # a few packages ship files of other Python versions: compileall says so and goes on
  touch "$1/.pcd-bytecode"
}

echo "[setup] creating/updating $VENV (first run: ~2 minutes)" >&2
[ -x "$VENV/bin/python" ] || { "$PY" -m venv "$VENV" && touch "$VENV/.pcd-bytecode"; }
pip=("$VENV/bin/python" -m pip --disable-pip-version-check -q)
# uv installs the ~180 packages (7 GB, most of it torch's CUDA libraries) in parallel: about a minute, where pip
# took about three (BENCHMARKS.md, "Set-up"). uv reads none of pip's configuration, so the machine's pip
# settings (indexes, find-links, constraints, CA bundle) are handed to it, and it weighs every index the way
# pip does (unsafe-best-match). Without uv (it cannot be installed), pip does the same installs.
install=("${pip[@]}" install)
uv=()  # `uv pip install` and pip's settings, less --python (each venv names its own)
if "${pip[@]}" install -r requirements/bootstrap.txt; then
  # --compile-bytecode: pip compiles what it installs, uv does not unless asked; without it, and with
  # PYTHONDONTWRITEBYTECODE set, every process (each Ray worker, each CLI call) compiles torch, Ray and
  # ManiSkill from source again: 2.3x the import time (benchmarks/import_time.py, BENCHMARKS.md "Set-up")
  uv=("$VENV/bin/uv" pip install -q --compile-bytecode --index-strategy unsafe-best-match)
  while IFS= read -r line; do
    key=${line%%=*}; key=${key##*.}; value=${line#*=}; value=${value#\'}; value=${value%\'}
    case $key in
      index-url) uv+=(--index-url "$value") ;;
      extra-index-url) for v in $value; do uv+=(--extra-index-url "$v"); done ;;
      find-links) for v in $value; do uv+=(--find-links "$v"); done ;;
      constraint) for v in $value; do uv+=(--constraint "$v"); done ;;
      cert) export SSL_CERT_FILE="$value" ;;
    esac
  done < <("$VENV/bin/python" -m pip --disable-pip-version-check config list 2>/dev/null | sort -u)  # no -q: it hides the list
  install=("${uv[@]}" --python "$VENV/bin/python")
else
  echo "[setup] uv could not be installed: pip does the installs (slower)" >&2
  "${pip[@]}" install --upgrade pip
fi
"${install[@]}" -r requirements/runtime.txt
"${install[@]}" --no-deps -r requirements/nodeps.txt
# sam2 compiles an optional CUDA extension unless told not to; it needs the installed torch to build.
if ! "$VENV/bin/python" -c "import sam2" 2>/dev/null; then
  SAM2_BUILD_CUDA=0 "${install[@]}" --no-deps --no-build-isolation sam2==1.1.0
fi
"${install[@]}" --no-deps -e .

# Exactly one cv2 provider (see requirements/runtime.txt).
if "$VENV/bin/python" -m pip show -q opencv-python >/dev/null 2>&1; then
  echo "[setup] opencv-python (GUI build) crept in; replacing it with the headless build" >&2
  "${pip[@]}" uninstall -y opencv-python
  "${pip[@]}" install --force-reinstall --no-deps opencv-python-headless
fi
"$VENV/bin/python" -c "import cv2, torch, torchvision, ray, mani_skill, sapien, sam2, wandb, websockets" \
  || { echo "[setup] import check failed" >&2; exit 1; }
compiled_once "$VENV"
# openpi's own client (numpy<2) in a side venv, for the protocol interoperability test (~10 s).
OPENPI_VENV="$ROOT/.venv-openpi"
if ! { { [ -x "$OPENPI_VENV/bin/python" ] || "$PY" -m venv "$OPENPI_VENV"; } &&
       "$OPENPI_VENV/bin/python" -m pip --disable-pip-version-check -q install -r requirements/openpi-client.txt &&
       "$OPENPI_VENV/bin/python" -c "import openpi_client"; }; then
  echo "[setup] openpi-client could not be installed: its interoperability test will be skipped" >&2
fi
# LeRobot in a venv of its own: lerobot 0.4.4 pins torch<2.11, this venv has torch 2.14. The LeRobot policy
# family serves its checkpoints from there (workers/policies/lerobot, docs/policies.md); ~1.5 min with uv, 8 GB.
LEROBOT_VENV="$ROOT/.venv-lerobot"
lerobot_install=("$LEROBOT_VENV/bin/python" -m pip --disable-pip-version-check -q install)
[ ${#uv[@]} -eq 0 ] || lerobot_install=("${uv[@]}" --python "$LEROBOT_VENV/bin/python")
if ! { { [ -x "$LEROBOT_VENV/bin/python" ] || { "$PY" -m venv "$LEROBOT_VENV" && touch "$LEROBOT_VENV/.pcd-bytecode"; }; } &&
       "${lerobot_install[@]}" -r requirements/lerobot.txt &&
       "$LEROBOT_VENV/bin/python" -c "import lerobot.policies.diffusion.modeling_diffusion, lerobot.policies.smolvla.modeling_smolvla, websockets, msgpack" &&
       compiled_once "$LEROBOT_VENV"; }; then
  echo "[setup] lerobot could not be installed: the LeRobot family's tests will be skipped" >&2
fi
compile_project
echo "$want" > "$STAMP"
echo "[setup] done" >&2
