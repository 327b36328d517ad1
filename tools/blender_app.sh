#!/usr/bin/env bash
# A real Blender program for the tests: Debian 13 ("trixie")'s blender package
# in a Debian root folder built once with debootstrap, outside the checkout.
#
# Usage:
#   tools/blender_app.sh build          build the root if missing or incomplete
#   tools/blender_app.sh version        print the Blender version it installed
#   tools/blender_app.sh exec CMD...    run CMD inside the root, in the checkout
#                                       (bound at /frog), with /proc, /sys, /dev
#
# The root lives in $FROG_BLENDER_APP (default ~/.cache/frog-jump/blender-trixie).
# Needs root (chroot, mount) and debootstrap; on a Debian/Ubuntu host that has
# apt-get, a missing debootstrap is installed. Without either it fails, saying
# so: the tests that need the program never skip silently.
#
# Idempotent: a stamp holding the sha256 of the package list marks a complete
# root, and `build` returns at once when it matches. debootstrap writes into
# root.partial and renames it when done, so an interrupted build starts that
# step over; an interrupted package install is finished (dpkg --configure -a)
# and repeated (apt-get is idempotent).
# Every mount is made in a private mount namespace (unshare), so it is visible
# only to this script's command and goes away with it, even when killed: two
# checkouts can use the same root at once, each seeing its own /frog.
set -euo pipefail

ROOT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
APP="${FROG_BLENDER_APP:-${XDG_CACHE_HOME:-$HOME/.cache}/frog-jump/blender-trixie}"
SUITE=trixie
MIRROR="${FROG_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
# libegl1: Blender 4.3 stops after an evolution without it ("Couldn't open
# libEGL.so.1"); python3-numpy: without it the extension's wheels are not
# unpacked. The rest make and capture the real window (tests/blender_app).
PACKAGES=(blender python3-numpy libegl1 libgl1 libgl1-mesa-dri xvfb xauth x11-apps netpbm
          xdotool)
STAMP="$APP/stamp"

log() { printf 'blender-app: %s\n' "$*" >&2; }
die() { printf 'blender-app: error: %s\n' "$*" >&2; exit 1; }

wanted_stamp() {
    printf '%s %s %s\n' "$SUITE" "$MIRROR" "${PACKAGES[*]}" | sha256sum | cut -d' ' -f1
}

is_complete() {
    [[ -f "$STAMP" && "$(cat "$STAMP")" == "$(wanted_stamp)" && -x "$APP/root/usr/bin/blender" ]]
}

need_root() {
    [[ "$(id -u)" == 0 ]] || die "needs root (chroot, mount) to $1; run it as root (CI runs as root)"
    command -v unshare >/dev/null || die "unshare (util-linux) is missing"
    unshare --mount --propagation private true 2>/dev/null \
        || die "cannot make a mount namespace (unshare --mount): root without CAP_SYS_ADMIN?"
}

# in_root ROOT CMD...: CMD inside ROOT with /proc, /sys, /dev and the checkout
# at /frog, in a mount namespace of its own (the mounts die with it).
in_root() {
    local root=$1
    shift
    unshare --mount --propagation private -- bash -euo pipefail -c '
        root=$1 checkout=$2
        shift 2
        mount -t proc proc "$root/proc"
        mount -t sysfs sysfs "$root/sys"
        mount --bind /dev "$root/dev"
        mount -t tmpfs tmpfs "$root/dev/shm"
        mount -t devpts devpts "$root/dev/pts" -o newinstance,ptmxmode=0666 2>/dev/null || true
        mkdir -p "$root/frog"
        mount --bind "$checkout" "$root/frog"
        cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
        # Blender lists the mounted file systems; minbase has no /etc/mtab
        [[ -e "$root/etc/mtab" ]] || ln -s /proc/self/mounts "$root/etc/mtab"
        exec chroot "$root" /usr/bin/env -i HOME=/root TERM="${TERM:-dumb}" LANG=C.UTF-8 \
            PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
            bash -c "cd /frog && exec \"\$@\"" bash "$@"
    ' bash "$root" "$ROOT_DIR" "$@"
}

ensure_debootstrap() {
    command -v debootstrap >/dev/null && return
    command -v apt-get >/dev/null \
        || die "debootstrap is missing and there is no apt-get to install it; install debootstrap"
    log "installing debootstrap on this host (apt-get)"
    apt-get update -q >&2 || die "apt-get update failed"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >&2 \
        || die "could not install debootstrap"
}

build() {
    if is_complete; then
        return 0
    fi
    need_root "build the Blender root in $APP"
    ensure_debootstrap
    mkdir -p "$APP"
    if [[ ! -d "$APP/root" ]]; then
        # Nothing is ever mounted here outside a namespace, so a partial root
        # left by an interruption is plain files.
        rm -rf "$APP/root.partial"
        log "debootstrap $SUITE into $APP/root (about 2 minutes)"
        debootstrap --variant=minbase "$SUITE" "$APP/root.partial" "$MIRROR" >&2 \
            || die "debootstrap $SUITE failed (log: $APP/root.partial/debootstrap/debootstrap.log)"
        mv "$APP/root.partial" "$APP/root"
    fi
    rm -f "$STAMP"
    log "installing ${PACKAGES[*]} in the root (about a minute)"
    in_root "$APP/root" bash -c \
        'export DEBIAN_FRONTEND=noninteractive; dpkg --configure -a && apt-get update -q && apt-get install -y -q --no-install-recommends "$@" && apt-get clean' \
        bash "${PACKAGES[@]}" >&2 || die "apt-get install in the root failed"
    local version
    version="$(in_root "$APP/root" blender --version 2>/dev/null | sed -n 's/^Blender \([0-9][^ ]*\).*/\1/p' | head -1)"
    [[ -n "$version" ]] || die "the installed blender does not print its version"
    echo "$version" >"$APP/blender-version"
    wanted_stamp >"$STAMP"
    log "Blender $version installed in $APP/root"
}

case "${1:-}" in
    build)
        build
        if is_complete; then log "Blender $(cat "$APP/blender-version") in $APP/root"; fi
        ;;
    version)
        is_complete || die "no complete Blender root in $APP: run \`make blender-app\`"
        cat "$APP/blender-version"
        ;;
    exec)
        shift
        [[ $# -gt 0 ]] || die "exec needs a command"
        is_complete || die "no complete Blender root in $APP: run \`make blender-app\`"
        need_root "run Blender in $APP"
        in_root "$APP/root" "$@"
        ;;
    *)
        sed -n '2,/^set -e/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
        exit 2
        ;;
esac
