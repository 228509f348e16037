# Sourced by scripts/setup and scripts/env.sh: the venv first on PATH; in the wheels mode (no ROS
# install sourced) the venv is also the ROS prefix of the PyPI wheels.
_AVALON_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export VIRTUAL_ENV="$_AVALON_ROOT/.venv"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
if [ "$(cat "$VIRTUAL_ENV/.avalon-mode" 2>/dev/null || echo wheels)" = wheels ]; then
  # ament and CMake find the wheels' packages under the venv prefix (share/<pkg>, lib/).
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
fi
mkdir -p "$_AVALON_ROOT/log"
