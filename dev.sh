#!/usr/bin/env bash
# One entry point for users and CI: creates or reuses .venv, installs uvs, then runs
#   ./dev.sh demo [ARGS]   the main job (uvs demo)
#   ./dev.sh test [ARGS]   the whole test suite (pytest; add -m "not slow" to skip end-to-end tests)
#   ./dev.sh uvs ARGS      any uvs command
set -euo pipefail
cd "$(dirname "$0")"
VENV=.venv

ensure_python() {
    if python3 -c 'import sys, venv, ensurepip; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
        return
    fi
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "dev.sh: installing python3 and python3-venv with apt-get" >&2
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
    fi
    python3 -c 'import sys, venv, ensurepip; sys.exit(sys.version_info < (3, 11))' || {
        echo "dev.sh: needs Python >= 3.11 with venv (Debian/Ubuntu: sudo apt-get install python3-venv)" >&2
        exit 1
    }
}

ensure_system_packages() {
    # Debian packages the project needs (offscreen rendering, ROS ...), one per line.
    local missing=()
    while read -r pkg; do
        [ -z "$pkg" ] || [ "${pkg:0:1}" = "#" ] && continue
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done < scripts/debian-packages.txt
    [ ${#missing[@]} -eq 0 ] && return
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "dev.sh: installing Debian packages: ${missing[*]}" >&2
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    else
        echo "dev.sh: missing Debian packages (run: sudo apt-get install ${missing[*]})" >&2
    fi
}

ensure_venv() {
    command -v dpkg-query >/dev/null && ensure_system_packages
    if [ ! -x "$VENV/bin/python" ]; then
        ensure_python
        python3 -m venv "$VENV"
    fi
    # Reinstall only when the project's dependencies changed.
    local stamp="$VENV/.installed-$(cat pyproject.toml scripts/debian-packages.txt | sha1sum | cut -c1-12)"
    if [ ! -f "$stamp" ]; then
        "$VENV/bin/python" -m pip install -q --upgrade pip
        # OpenCV wheels share the cv2 folder: keep only the one pyproject.toml names
        "$VENV/bin/python" -m pip uninstall -q -y opencv-python opencv-python-headless \
            opencv-contrib-python-headless 2>/dev/null || true
        "$VENV/bin/python" -m pip install -q -e ".[dev,sim,dynamics]"
        rm -f "$VENV"/.installed-* && touch "$stamp"
    fi
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
    demo) ensure_venv; exec "$VENV/bin/uvs" demo "$@" ;;
    test) ensure_venv; exec "$VENV/bin/python" -m pytest "$@" ;;
    uvs)  ensure_venv; exec "$VENV/bin/uvs" "$@" ;;
    *) echo "usage: ./dev.sh demo [ARGS] | ./dev.sh test [PYTEST ARGS] | ./dev.sh uvs ARGS" >&2; exit 2 ;;
esac
