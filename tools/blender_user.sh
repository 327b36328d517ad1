#!/usr/bin/env bash
# Inside the Blender root (tools/blender_app.sh exec), in the checkout: install
# the extension zip as a user does, into a fresh user folder, then run CMD with
# that folder as Blender's user resources; with --xvfb, on a fresh X display.
#
# Usage: bash tools/blender_user.sh [--xvfb] CMD...
# The X screen is $FROG_XVFB_SCREEN (default 1600x900x24).
#
# pytest for the program's Python comes from .blender-site/app (`make
# blender-app-site`), which has neither mujoco nor cma: the add-on must use
# the wheels bundled in its zip.
set -euo pipefail

xvfb=0
if [[ "${1:-}" == --xvfb ]]; then xvfb=1; shift; fi
[[ $# -gt 0 ]] || { echo "blender_user: no command" >&2; exit 2; }
shopt -s nullglob
zips=(dist/frog_jump-*-linux_x64.zip)
[[ ${#zips[@]} == 1 ]] || { echo "blender_user: want one dist/frog_jump-*-linux_x64.zip" \
    "(make extension), found ${#zips[@]}" >&2; exit 2; }
user="$(mktemp -d /tmp/frog-blender-user.XXXXXX)"
xvfb_pid=
cleanup() {
    if [[ -n "$xvfb_pid" ]]; then kill "$xvfb_pid" 2>/dev/null || true; wait "$xvfb_pid" || true; fi
    rm -rf "$user"
}
trap cleanup EXIT
export BLENDER_USER_RESOURCES="$user"
export FROG_BLENDER_SITE="$PWD/.blender-site/app"
blender -b --factory-startup --command extension install-file -r user_default -e "${zips[0]}"
if ((xvfb)); then
    # -displayfd: Xvfb picks a free display and writes its number once it listens
    fifo="$user/display"
    mkfifo "$fifo"
    Xvfb -displayfd 4 -screen 0 "${FROG_XVFB_SCREEN:-1600x900x24}" -nolisten tcp 4>"$fifo" >"$user/xvfb.log" 2>&1 &
    xvfb_pid=$!
    read -r display <"$fifo"
    export DISPLAY=":$display"
    echo "blender_user: Xvfb on $DISPLAY"
fi
status=0
"$@" || status=$?
exit "$status"
