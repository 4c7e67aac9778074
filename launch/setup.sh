#!/usr/bin/env bash
# One-command setup on Debian 12: installs exactly the missing Debian packages, makes sure
# LibTorch will call OpenBLAS (not the reference BLAS), then configures and builds into build/.
#
# Usage: launch/setup.sh [--no-build] [--build-dir DIR] [extra cmake -D options...]
# Idempotent: a second run installs nothing and only rebuilds what changed.
# Runs as root (apt-get); as another user it uses sudo when it has to install something.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build_dir="$root/build"
do_build=1
cmake_extra=()

while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) do_build=0 ;;
    --build-dir) build_dir="$2"; shift ;;
    -D*) cmake_extra+=("$1") ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "setup: unknown argument '$1' (expected --no-build, --build-dir DIR or -DVAR=VALUE)" >&2; exit 2 ;;
  esac
  shift
done

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] error: %s\n' "$*" >&2; exit 1; }

# Everything the project builds, tests and runs with, all from Debian 12.
packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config ccache git clang-format
  clang-14 libclang-rt-14-dev
  # libraries fixed by the product design
  libtorch-dev libopenblas0-openmp
  libeigen3-dev
  libzmq3-dev cppzmq-dev
  libmsgpack-cxx-dev libboost-dev
  libmujoco-dev libqhull-dev libtinyxml2-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # packaged helpers: config, command line, logging, JSON, zip (.npz/.pth), images
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev libzip-dev libpng-dev zlib1g-dev
  # the text encoder's synonym lexicon: WordNet's library and its data
  wordnet-dev wordnet-base
  # the sentence-T5 text encoder's tokeniser
  libsentencepiece-dev
  # sim rendering: MuJoCo's renderer in a headless EGL context (device platform, Mesa's
  # software rasteriser when there is no GPU), and ffmpeg for the report's MP4 video
  libegl-dev libopengl-dev libgl1-mesa-dri ffmpeg
  # tests: an independent Python client of the wire format (msgs/README.md)
  python3-msgpack python3-zmq
  # run.sh: its summary reads the sim report's JSON
  jq
  # tests: the web console in a real browser (headless, software WebGL)
  chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

if [ ${#missing[@]} -eq 0 ]; then
  say "all ${#packages[@]} Debian packages are installed"
else
  say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  as_root apt-get update -q || die "apt-get update failed"
  if ! as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"; then
    # Name the package(s) that cannot be installed, one by one, so the message is actionable.
    for p in "${missing[@]}"; do
      as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$p" \
        >/dev/null 2>&1 || die "cannot install Debian package '$p' (apt-get install $p failed)"
    done
    die "apt-get install failed for: ${missing[*]}"
  fi
fi

# LibTorch links libblas.so.3, which the alternatives system resolves. The reference BLAS is
# many times slower than OpenBLAS, so point the alternative at the OpenMP OpenBLAS (LibTorch
# uses libgomp). Never touch OPENBLAS_CORETYPE: it is set on these machines for correctness.
arch="$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)"
for lib in libblas.so.3 liblapack.so.3; do
  name="$lib-$arch"
  want="/usr/lib/$arch/openblas-openmp/$lib"
  current="$(readlink -f "/etc/alternatives/$name" 2>/dev/null || true)"
  if [ ! -e "$want" ]; then
    die "$want is missing although libopenblas0-openmp is installed"
  fi
  if [ "$current" != "$(readlink -f "$want")" ]; then
    say "selecting $want for $name (was: ${current:-none})"
    as_root update-alternatives --set "$name" "$want" >/dev/null
  fi
done
say "BLAS: $(readlink -f "/etc/alternatives/libblas.so.3-$arch")"

# The web console's JavaScript (three.js, uPlot; puppeteer-core for its browser test) from the npm
# registry, exactly as web/page/package-lock.json pins it. Node.js and npm come with Debian when
# the machine has none (an existing installation, e.g. a newer one, is kept).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  say "installing Node.js and npm (Debian's nodejs, npm)"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
    nodejs npm || die "cannot install Debian packages 'nodejs' and 'npm'"
fi
page="$root/web/page"
installed="$page/node_modules/.package-lock.json"
if [ ! -f "$installed" ] || [ "$page/package-lock.json" -nt "$installed" ]; then
  say "installing the web console's npm packages (npm ci in web/page)"
  (cd "$page" && npm ci --no-audit --no-fund --loglevel=error) ||
    die "npm ci in web/page failed (the npm registry must be reachable)"
else
  say "the web console's npm packages are installed"
fi

[ "$do_build" -eq 1 ] || exit 0

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

if [ ! -f "$build_dir/build.ninja" ] || [ ${#cmake_extra[@]} -gt 0 ]; then
  say "configuring $build_dir (Ninja, RelWithDebInfo)"
  cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "${launcher[@]}" "${cmake_extra[@]}"
fi
say "building $build_dir with $(nproc) jobs"
cmake --build "$build_dir" -j "$(nproc)"
say "done"
