#!/usr/bin/env bash
# Installs the Debian 12 packages that poresift builds and tests with, if any are missing.
# Everything comes from Debian's archive: no other download happens.
set -euo pipefail

packages=(
  cmake make g++ pkg-config
  libcli11-dev libfmt-dev nlohmann-json3-dev libtomlplusplus-dev libcgal-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenmpi-dev openmpi-bin
  python3 python3-numpy python3-matplotlib python3-scipy
  python3-dev pybind11-dev python3-pytest python3-pandas python3-nbclient python3-nbformat python3-ipykernel
  lammps  # /usr/bin/lmp: tests/cli/test_bed_lammps_cli.py runs the decks of `poresift bed --export-lammps`
)

missing=()
for p in "${packages[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "poresift: installing missing Debian packages: ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    sudo="sudo"
  else
    echo "poresift: not root and no sudo; install these packages first: ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
