# Sourced by the Makefile and the tests' subprocesses: the environment rendering and workers need.
# Keeps every cache inside the project, never prompts, keeps Ray on loopback.
_pcd_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PCD_CACHE="${PCD_CACHE:-$_pcd_root/.cache}"
# shellcheck disable=SC1091
[ -s "$PCD_CACHE/vulkan/env.sh" ] && . "$PCD_CACHE/vulkan/env.sh"
export MS_ASSET_DIR="${MS_ASSET_DIR:-$PCD_CACHE/ms_assets}"
export MESA_SHADER_CACHE_DIR="${MESA_SHADER_CACHE_DIR:-$PCD_CACHE/mesa_shader}"
export MS_SKIP_ASSET_DOWNLOAD_PROMPT=1
export RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0
export RAY_AUTH_MODE="${RAY_AUTH_MODE:-disabled}"
export WANDB_MODE="${WANDB_MODE:-offline}"
export PATH="$_pcd_root/.venv/bin:$PATH"
unset _pcd_root
