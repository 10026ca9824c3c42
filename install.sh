#!/usr/bin/env bash
# Install ggl into ./.venv, with the system libraries it needs.
#   ./install.sh          the renderer (Mesa EGL/OpenGL libraries + the Python package)
#   ./install.sh --test   also the test extras, Debian's Chromium (browser tests) and Xvfb (window test)
set -euo pipefail
cd "$(dirname "$0")"

want_test=0
[[ "${1:-}" == "--test" ]] && want_test=1

missing_libs() {
  local miss=()
  for lib in libEGL.so.1 libGL.so.1; do
    ldconfig -p 2>/dev/null | grep "$lib" >/dev/null || miss+=("$lib")
  done
  # llvmpipe (the software rasteriser) lives in Mesa's DRI drivers
  if ! compgen -G "/usr/lib/*/dri/swrast_dri.so" >/dev/null && ! compgen -G "/usr/lib/dri/swrast_dri.so" >/dev/null \
     && ! compgen -G "/usr/lib/*/libgallium*" >/dev/null; then
    miss+=("mesa-dri")
  fi
  echo "${miss[@]:-}"
}

apt_install() {
  local pkgs=("$@")
  if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
    echo "ggl: installing system packages: ${pkgs[*]}" >&2
    DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${pkgs[@]}" >/dev/null
  else
    echo "ggl: missing system packages; run this, then ./install.sh again:" >&2
    echo "    sudo apt-get install -y ${pkgs[*]}" >&2
    exit 3
  fi
}

MESA_PKGS=(libegl1 libgl1 libgles2 libegl-mesa0 libgl1-mesa-dri libgbm1)
if [[ -n "$(missing_libs)" ]]; then
  apt_install "${MESA_PKGS[@]}"
fi

if [[ $want_test -eq 1 ]]; then
  test_pkgs=()
  command -v chromium >/dev/null || test_pkgs+=(chromium)     # browser tests (Playwright)
  command -v Xvfb >/dev/null || test_pkgs+=(xvfb)             # ggl watch --window on a virtual display
  if [[ ${#test_pkgs[@]} -gt 0 ]]; then
    apt_install "${test_pkgs[@]}"
  fi
fi

PY=${PYTHON:-python3}
if [[ ! -x .venv/bin/python ]]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null 2>&1 || true
if [[ $want_test -eq 1 ]]; then
  .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]'
else
  .venv/bin/python -m pip install -q --disable-pip-version-check .
fi
echo "ggl: installed into $(pwd)/.venv (run .venv/bin/ggl)" >&2
