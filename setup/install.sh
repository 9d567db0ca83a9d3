#!/usr/bin/env bash
# RATS installer: Debian packages + a Python venv on top of Debian's ROS modules.
# Idempotent: on a ready machine it only checks and returns within seconds.
#
#   setup/install.sh            Debian packages + .venv with setup/requirements.txt
#   setup/install.sh --bench    also setup/requirements-bench.txt (Open3D, large)
#
# Environment: VENV (default <repo>/.venv), SYSTEM_PYTHON (default /usr/bin/python3).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(dirname "$here")
venv=${VENV:-$repo/.venv}
system_python=${SYSTEM_PYTHON:-/usr/bin/python3}
bench=0
[ "${1:-}" = "--bench" ] && bench=1

say() { echo "[setup] $*"; }
die() { echo "[setup] ERROR: $*" >&2; exit 1; }

[ -r /etc/debian_version ] || die "this installer targets Debian 12 (bookworm); /etc/debian_version not found."

# --- Debian packages ---------------------------------------------------------------------------
not_installed() {  # prints those of the given packages that dpkg does not have installed
  local p status
  for p in "$@"; do
    status=$(dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null || true)
    [[ "$status" == ii* ]] || echo "$p"
  done
}
mapfile -t wanted < <(grep -v -E '^\s*(#|$)' "$here/debian-packages.txt" | awk '{print $1}')
mapfile -t missing < <(not_installed "${wanted[@]}")
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${#missing[@]} Debian package(s): ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
      SUDO=sudo
    else
      die "${#missing[@]} Debian package(s) are missing and installing them needs root.
        Run 'sudo make setup' once (or as root), or install them yourself:
        apt-get install ${missing[*]}"
    fi
  else
    SUDO=
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq || die "'apt-get update' failed: check the network and /etc/apt/sources.list*, then run 'make setup' again."
  if ! $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"; then
    # apt also fails when a post-install script of an indirect dependency fails (e.g.
    # ca-certificates-java, pulled in by VTK through libpcl-dev, on a read-only /etc/ssl/certs).
    # What counts is whether every package RATS lists is installed now.
    mapfile -t still < <(not_installed "${missing[@]}")
    if [ ${#still[@]} -eq 0 ]; then
      say "WARNING: apt reported errors, but every listed package is installed; continuing."
      say "         Not configured (not used by RATS directly): $(dpkg --audit 2>/dev/null | awk '/^ [a-z0-9]/{print $1}' | tr '\n' ' ')"
    else
      die "'apt-get install' failed for: ${still[*]}
        Check the network and the apt sources, or whether a package name changed
        (apt-cache policy NAME), edit setup/debian-packages.txt and run 'make setup' again."
    fi
  fi
else
  say "Debian packages: all ${#wanted[@]} present"
fi

# --- loopback name ----------------------------------------------------------------------------
# roslaunch and rostest resolve the local machine as "localhost"; a bare system (a debootstrap
# root, some containers) may have no /etc/hosts entry for it.
if ! getent hosts localhost >/dev/null 2>&1; then
  if [ "$(id -u)" -eq 0 ]; then
    say "'localhost' does not resolve (roslaunch needs it): adding '127.0.0.1 localhost' to /etc/hosts"
    echo "127.0.0.1 localhost" >> /etc/hosts
  else
    die "'localhost' does not resolve, and roslaunch needs it: add '127.0.0.1 localhost' to /etc/hosts (as root)."
  fi
fi

# --- Python venv -------------------------------------------------------------------------------
[ -x "$system_python" ] || die "$system_python not found: Debian's ROS modules belong to it (apt-get install python3)."
if [ ! -x "$venv/bin/python" ]; then
  say "creating venv $venv (from $system_python, with system site packages)"
  "$system_python" -m venv --system-site-packages "$venv" \
    || die "could not create the venv: install python3-venv (apt-get install python3-venv) and retry."
fi
"$venv/bin/python" -c 'import rospy, actionlib, genpy' 2>/dev/null \
  || die "the venv at $venv does not see Debian's ROS modules; remove it (rm -rf $venv) and run 'make setup' again."

pip_install() {  # $1 = requirements file; skipped when its hash is unchanged since the last success
  local req=$1 stamp="$venv/.$(basename "$1").sha256"
  local sum; sum=$(sha256sum "$req" | cut -d' ' -f1)
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sum" ]; then
    say "$(basename "$req"): up to date"
    return
  fi
  say "pip install -r $(basename "$req")"
  "$venv/bin/python" -m pip install -q -r "$req" \
    || die "pip could not install $(basename "$req"): check the network / package index, then run 'make setup' again."
  echo "$sum" > "$stamp"
}
pip_install "$here/requirements.txt"
[ $bench -eq 1 ] && pip_install "$here/requirements-bench.txt"
say "ready in ${SECONDS}s (venv: $venv)"
