#!/usr/bin/env bash
# Installs every Debian 12 package QuadPiPS needs to build, test and cross-compile.
# Idempotent: when everything is present it prints nothing and exits 0.
#   toolchains/install-deps.sh              host build + tests
#   toolchains/install-deps.sh --arch arm64 also the arm64 multiarch libraries for the jetson preset
# Only the distribution's package manager is used; nothing is downloaded from elsewhere.
set -euo pipefail

arch_extra=""
while [ $# -gt 0 ]; do
  case "$1" in
    --arch) arch_extra="${2:-}"; shift 2 ;;
    --arch=*) arch_extra="${1#--arch=}"; shift ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown argument '$1' (expected --arch arm64)" >&2; exit 2 ;;
  esac
done
if [ -n "$arch_extra" ] && [ "$arch_extra" != "arm64" ]; then
  echo "install-deps.sh: --arch '$arch_extra' not supported (expected arm64)" >&2; exit 2
fi

# Host tools and libraries.
host_pkgs=(
  build-essential cmake ninja-build pkg-config file git
  libeigen3-dev libopencv-dev libopencv-contrib-dev coinor-libipopt-dev
  liburdfdom-dev libsocketcan-dev libfastrtps-dev libfastcdr-dev fastddsgen
  cyclonedds-dev cyclonedds-tools libyaml-cpp-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev
  python3-torch python3-onnx python3-opencv python3-numpy nlohmann-json3-dev parallel
  clang libclang-rt-14-dev
)
# The aarch64 cross build: the cross compiler and qemu on the host, and the target libraries in a
# sysroot of their own. Debian's arm64 -dev packages are not co-installable with the amd64 ones
# (OpenCV, Ipopt, yaml-cpp would replace the host's), so they are extracted with mmdebstrap from
# the distribution's own archive, as configured in this machine's apt sources.
arm64_host_pkgs=(g++-aarch64-linux-gnu qemu-user-static mmdebstrap)
arm64_sysroot_pkgs=(
  libc6-dev libstdc++-12-dev libeigen3-dev libopencv-dev libopencv-contrib-dev
  coinor-libipopt-dev liburdfdom-dev libsocketcan-dev libfastrtps-dev libfastcdr-dev
  libyaml-cpp-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev nlohmann-json3-dev
)
SYSROOT="${QUADPIPS_SYSROOT:-/opt/quadpips/sysroot-arm64}"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing() {
  local p out=()
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      out+=("$p")
    fi
  done
  if [ "${#out[@]}" -gt 0 ]; then printf '%s\n' "${out[@]}"; fi
}

want=("${host_pkgs[@]}")
if [ "$arch_extra" = "arm64" ]; then want+=("${arm64_host_pkgs[@]}"); fi

export DEBIAN_FRONTEND=noninteractive
mapfile -t todo < <(missing "${want[@]}")
if [ "${#todo[@]}" -gt 0 ]; then
  echo "install-deps.sh: installing ${#todo[@]} package(s): ${todo[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${todo[@]}" >/dev/null
  echo "install-deps.sh: host packages done"
fi

if [ "$arch_extra" = "arm64" ]; then
  stamp="$SYSROOT/.quadpips-sysroot"
  want_stamp="bookworm arm64 ${arm64_sysroot_pkgs[*]}"
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want_stamp" ]; then
    sources=/etc/apt/sources.list.d/debian.sources
    [ -f "$sources" ] || sources=/etc/apt/sources.list
    echo "install-deps.sh: building the arm64 sysroot in $SYSROOT (from $sources)"
    $SUDO rm -rf "$SYSROOT.tmp"
    $SUDO mkdir -p "$(dirname "$SYSROOT")"
    inc=$(IFS=,; echo "${arm64_sysroot_pkgs[*]}")
    if ! $SUDO mmdebstrap --quiet --variant=extract --arch=arm64 --include="$inc" bookworm "$SYSROOT.tmp" "$sources" \
        >"${TMPDIR:-/tmp}/quadpips-mmdebstrap.log" 2>&1; then
      echo "install-deps.sh: mmdebstrap failed; see ${TMPDIR:-/tmp}/quadpips-mmdebstrap.log" >&2
      tail -20 "${TMPDIR:-/tmp}/quadpips-mmdebstrap.log" >&2
      exit 1
    fi
    $SUDO rm -rf "$SYSROOT"
    $SUDO mv "$SYSROOT.tmp" "$SYSROOT"
    echo "$want_stamp" | $SUDO tee "$stamp" >/dev/null
    echo "install-deps.sh: arm64 sysroot done"
  fi
  # --variant=extract runs no maintainer scripts, so Debian's alternatives never put libblas/liblapack
  # in the linker's path (they live in blas/ and lapack/); Ipopt's link line asks for -lblas -llapack.
  multiarch="$SYSROOT/usr/lib/aarch64-linux-gnu"
  for lib in blas lapack; do
    if [ -e "$multiarch/$lib/lib$lib.so.3" ] && [ ! -e "$multiarch/lib$lib.so" ]; then
      $SUDO ln -sf "$lib/lib$lib.so.3" "$multiarch/lib$lib.so.3"
      $SUDO ln -sf "lib$lib.so.3" "$multiarch/lib$lib.so"
    fi
  done
fi
