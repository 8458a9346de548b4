#!/usr/bin/env bash
# One entry point for users and CI: creates or reuses .venv, installs uvs, then runs
#   ./dev.sh demo [ARGS]   the main job (uvs demo); installs uvs[sim,gui] (gui: OpenCV with its
#                          window; the headless extra is the other OpenCV, for servers)
#   ./dev.sh test [ARGS]   the whole test suite (pytest on every core; add -m "not slow" to skip
#                          end-to-end tests, -n 0 for one process);
#                          installs uvs[dev,sim,gui,dynamics]
#   ./dev.sh uvs ARGS      any uvs command; `./dev.sh uvs dynamics ...` adds the dynamics extra (torch)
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

# What each command installs (pip extras). A profile whose extras are a subset of another's is
# satisfied by it: test, then demo, installs nothing more.
declare -A EXTRAS=([demo]="sim,gui" [dynamics]="sim,gui,dynamics" [test]="dev,sim,gui,dynamics")

includes() {  # includes A B: every extra of profile B is one of profile A's
    local extra
    for extra in ${EXTRAS[$2]//,/ }; do
        [[ ",${EXTRAS[$1]}," == *",$extra,"* ]] || return 1
    done
}

pip_install() { "$VENV/bin/python" -m pip install -q "$@"; }

ensure_venv() {  # ensure_venv PROFILE
    local profile=$1
    command -v dpkg-query >/dev/null && ensure_system_packages
    if [ ! -x "$VENV/bin/python" ]; then
        ensure_python
        python3 -m venv "$VENV"
    fi
    # Reinstall only when the project's dependencies (or this script) changed.
    local hash stamp other
    hash=$(cat pyproject.toml scripts/debian-packages.txt dev.sh | sha1sum | cut -c1-12)
    stamp="$VENV/.installed-$profile-$hash"
    [ -f "$stamp" ] && return
    for other in "$VENV"/.installed-*; do [[ $other == *-"$hash" ]] || rm -f "$other"; done
    pip_install --upgrade pip
    if [[ ${EXTRAS[$profile]} == *dynamics* ]] && ! "$VENV/bin/python" -c 'import torch' 2>/dev/null; then
        # torch first, as the CPU build: the extra's range alone would pick a multi-GB CUDA build
        pip_install torch==2.13.0
    fi
    # the distribution was called "uvs" before it became uvs-servo: drop that one from old venvs
    "$VENV/bin/python" -m pip uninstall -q -y uvs 2>/dev/null || true
    pip_install -e ".[${EXTRAS[$profile]}]"
    # One OpenCV wheel (every profile has the gui extra's). A venv made before the base stopped
    # installing the headless one still has it: both fill the same cv2 folder, so removing it
    # takes files of the GUI wheel with it, which is then reinstalled.
    if "$VENV/bin/python" -m pip show -q opencv-contrib-python-headless 2>/dev/null; then
        "$VENV/bin/python" -m pip uninstall -q -y opencv-contrib-python-headless
        local cv
        cv=$("$VENV/bin/python" -c 'from importlib.metadata import version; print(version("opencv-contrib-python"))')
        pip_install --force-reinstall --no-deps "opencv-contrib-python==$cv"
    fi
    for other in "${!EXTRAS[@]}"; do
        if includes "$profile" "$other"; then touch "$VENV/.installed-$other-$hash"; fi
    done
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
    demo) ensure_venv demo; exec "$VENV/bin/uvs" demo "$@" ;;
    # one worker per core (pytest-xdist; the ROS 1 files share one: see tests/conftest.py);
    # -n 0 runs it in one process
    test) ensure_venv test; exec "$VENV/bin/python" -m pytest -n auto --dist loadgroup "$@" ;;
    uvs)
        if [ "${1:-}" = dynamics ]; then ensure_venv dynamics; else ensure_venv demo; fi
        exec "$VENV/bin/uvs" "$@" ;;
    *) echo "usage: ./dev.sh demo [ARGS] | ./dev.sh test [PYTEST ARGS] | ./dev.sh uvs ARGS" >&2; exit 2 ;;
esac
