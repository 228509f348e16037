# Usage: source scripts/env.sh   (bash) — python, generated messages and executables of Avalon.
_AVALON_ENV_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$_AVALON_ENV_ROOT/install/setup.bash" ]; then
  echo "avalon: not built yet; running scripts/setup" >&2
  "$_AVALON_ENV_ROOT/scripts/setup" || return 1 2>/dev/null || exit 1
fi
# shellcheck source=/dev/null
source "$_AVALON_ENV_ROOT/scripts/_prefix.sh"
# colcon's setup.bash is not nounset-safe
_avalon_had_u=0; case $- in *u*) _avalon_had_u=1; set +u ;; esac
# shellcheck source=/dev/null
source "$_AVALON_ENV_ROOT/install/setup.bash"
[ $_avalon_had_u = 1 ] && set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export AVALON_ROOT="$_AVALON_ENV_ROOT"
# discovery timing (config/fastdds.xml says why); a profile file of the user's wins
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$AVALON_ROOT/config/fastdds.xml}"
case ":$PATH:" in *":$AVALON_ROOT/scripts:"*) ;; *) export PATH="$AVALON_ROOT/scripts:$PATH" ;; esac
unset _AVALON_ENV_ROOT _avalon_had_u
