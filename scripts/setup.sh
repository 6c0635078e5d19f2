#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian/Ubuntu machine (Debian 12 with only git and
# ca-certificates is enough): Python >= 3.11 with venv, the system libraries open3d, MuJoCo
# and Playwright's bundled node need, a .venv with the project installed (editable, with the
# dev extras), and, when SURFSTUDY_BROWSER=1, Debian's chromium for the browser tests. Fast
# when nothing changed: a stamp file keyed on pyproject.toml skips pip. A half-made .venv
# (a python without pip, left by `python3 -m venv` without python3-venv) is rebuilt.
#
# The steps are functions so tests can run them one by one: `source scripts/setup.sh` defines
# them without running anything.
set -euo pipefail

# libegl1/libgl1 are the GLVND dispatchers; libegl-mesa0 and libgl1-mesa-dri the Mesa drivers
# behind them that MuJoCo's headless EGL rendering actually runs on (software, no GPU here).
# libatomic1: Playwright's bundled node links against it.
APT_BASE=(libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libgomp1 libusb-1.0-0 libatomic1)
APT_BROWSER=(chromium fonts-dejavu-core)

# The first python3.X >= 3.11 on PATH (printed), or status 1.
find_python() {
  local cand
  for cand in python3.13 python3.12 python3.11 python3; do
    if command -v "$cand" >/dev/null 2>&1 &&
      "$cand" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
      command -v "$cand"
      return 0
    fi
  done
  return 1
}

# Whether python $1 can make a venv with pip (Debian splits venv/ensurepip into python3-venv).
python_makes_venvs() {
  "$1" -c 'import ensurepip, venv' >/dev/null 2>&1
}

# The Debian packages this machine needs, one a line, given the python found ($1, may be empty).
wanted_packages() {
  local py="${1:-}"
  local pkgs=("${APT_BASE[@]}")
  if [ -z "$py" ]; then
    pkgs+=(python3 python3-venv)
  elif ! python_makes_venvs "$py"; then
    pkgs+=(python3-venv)
  fi
  if [ "${SURFSTUDY_BROWSER:-0}" = "1" ]; then pkgs+=("${APT_BROWSER[@]}"); fi
  printf '%s\n' "${pkgs[@]}"
}

# Of the packages given, those dpkg does not list as installed, one a line.
missing_packages() {
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

# Install the packages given (as root), or print the apt-get line and fail.
install_packages() {
  [ $# -gt 0 ] || return 0
  if [ "$(id -u)" = "0" ]; then
    echo "setup: installing Debian packages: $*" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq --no-install-recommends "$@" >/dev/null
  else
    echo "setup: missing Debian packages; run as root:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y $*" >&2
    return 1
  fi
}

# Whether the venv at $1 has a python >= 3.11 that runs and has pip.
venv_is_usable() {
  [ -x "$1/bin/python" ] &&
    "$1/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1 &&
    "$1/bin/python" -m pip --version >/dev/null 2>&1
}

# Make sure $2 is a usable venv made with python $1: rebuild a half-made one, remove what a
# failed `python -m venv` leaves behind.
ensure_venv() {
  local py="$1" venv="$2"
  if [ -e "$venv" ] && ! venv_is_usable "$venv"; then
    echo "setup: $venv is incomplete (no pip, or its python does not run); rebuilding it" >&2
    rm -rf -- "$venv"
  fi
  if [ ! -e "$venv" ]; then
    echo "setup: creating $venv with $py" >&2
    if ! "$py" -m venv "$venv" || ! venv_is_usable "$venv"; then
      rm -rf -- "$venv"
      echo "setup: '$py -m venv $venv' did not give a venv with pip; on Debian/Ubuntu install" \
        "python3-venv (sudo apt-get install -y python3-venv) and run this again" >&2
      return 1
    fi
  fi
}

main() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  local py wanted missing
  py=$(find_python || true)
  mapfile -t wanted < <(wanted_packages "$py")
  if command -v dpkg-query >/dev/null 2>&1; then
    mapfile -t missing < <(missing_packages "${wanted[@]}")
    install_packages "${missing[@]}"
  else
    echo "setup: no dpkg here; install the equivalents of: ${wanted[*]}" >&2
  fi
  [ -n "$py" ] || py=$(find_python) ||
    { echo "setup: Python >= 3.11 is required (found none on PATH)" >&2; exit 1; }

  ensure_venv "$py" .venv
  local stamp=.venv/.surfstudy-installed want
  want=$(sha256sum pyproject.toml | cut -d' ' -f1)
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "setup: installing surfstudy and its dev extras into .venv" >&2
    .venv/bin/python -m pip install -q --upgrade pip >/dev/null
    .venv/bin/python -m pip install -q -e ".[dev]"
    echo "$want" >"$stamp"
  fi
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  main "$@"
fi
