#!/usr/bin/env bash
# Builds cfddemFoam against Debian's OpenFOAM v1912 with plain g++ (no wmake, no OpenFOAM
# environment): runs install.sh, builds the bridge library (the cfddem-bridge crate) when its crate
# is in the workspace, then compiles and links the solver only if a source, the bridge header, the
# library or this script changed.
#
#   binary:  ${CARGO_TARGET_DIR:-<repo>/target}/openfoam/bin/cfddemFoam
#   library: libcfddem_bridge.so in ${CFDDEM_BRIDGE_LIB_DIR:-${CARGO_TARGET_DIR:-<repo>/target}/release}
#
# The binary finds the library through its rpath; at run time it needs WM_PROJECT_DIR=/usr/share/openfoam.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$repo/target}"
of="${CFDDEM_CACHE:-$HOME/.cache/cfddem}/openfoam-v1912"
src="$here/cfddemFoam"
include="$here/bridge/include"
out="$target/openfoam"
bin="$out/bin/cfddemFoam"

say() { printf 'openfoam build: %s\n' "$*"; }
t0=$(date +%s)
elapsed() { echo "$(($(date +%s) - t0)) s"; }

"$here/install.sh"

# The bridge library. Built here (cargo is a no-op when it is up to date) unless a directory
# holding a prebuilt one is given.
if [ -n "${CFDDEM_BRIDGE_LIB_DIR:-}" ]; then
  lib_dir="$CFDDEM_BRIDGE_LIB_DIR"
  say "bridge library from CFDDEM_BRIDGE_LIB_DIR=$lib_dir"
else
  lib_dir="$target/release"
  if [ -f "$here/bridge/Cargo.toml" ]; then
    say "cargo build --release -p cfddem-bridge"
    (cd "$repo" && CARGO_TARGET_DIR="$target" nice cargo build --release -q -p cfddem-bridge)
  fi
fi
lib="$lib_dir/libcfddem_bridge.so"
if [ ! -f "$lib" ]; then
  echo "openfoam build: $lib is missing: cfddemFoam links to the bridge library of the" \
    "cfddem-bridge crate (adapters/openfoam/bridge), which is not built (is the crate in the workspace?)" >&2
  exit 1
fi
lib_dir="$(cd "$lib_dir" && pwd)"
lib="$lib_dir/libcfddem_bridge.so"

# Up to date? The binary must be newer than every input, and linked to the same library path.
inputs=("$src"/*.C "$src"/*.H "$include"/cfddem_bridge.h "$lib" "$0")
stamp="$out/bin/.cfddemFoam.lib"
if [ -x "$bin" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$lib" ]; then
  newer=$(find "${inputs[@]}" -newer "$bin" -print -quit)
  if [ -z "$newer" ]; then
    say "cfddemFoam up to date ($bin)"
    exit 0
  fi
fi

# The flags of Debian's build (label 32-bit, double precision), the headers of the same version
flags=(-std=c++14 -m64 -pthread -fPIC -O3 -DOPENFOAM=1912 -DWM_DP -DWM_LABEL_SIZE=32 -DNoRepository
  -ftemplate-depth-100 -Wall -Wno-unused-parameter -Wno-old-style-cast -Wno-attributes)
incs=()
for lib_src in OpenFOAM OSspecific/POSIX finiteVolume meshTools sampling TurbulenceModels/turbulenceModels \
  TurbulenceModels/incompressible dynamicMesh dynamicFvMesh fvOptions; do
  incs+=(-I"$of/src/$lib_src/lnInclude")
done
incs+=(-I"$of/src/transportModels" -I"$of/src/transportModels/incompressible/singlePhaseTransportModel"
  -I"$src" -I"$include")

mkdir -p "$out/obj" "$out/bin"
for f in "$src"/*.C; do
  o="$out/obj/$(basename "${f%.C}").o"
  say "g++ $(basename "$f")"
  nice g++ "${flags[@]}" "${incs[@]}" -c "$f" -o "$o"
done

say "linking $bin"
nice g++ -m64 -pthread -fPIC -o "$bin.tmp" "$out"/obj/*.o \
  -Xlinker --add-needed -Xlinker --no-as-needed \
  -lfiniteVolume -lfvOptions -lmeshTools -lsampling -lturbulenceModels -lincompressibleTurbulenceModels \
  -lincompressibleTransportModels -ldynamicMesh -ldynamicFvMesh -ltopoChangerFvMesh -latmosphericModels \
  -lOpenFOAM -L"$lib_dir" -lcfddem_bridge -Wl,-rpath,"$lib_dir" -ldl -lm
mv "$bin.tmp" "$bin"
echo "$lib" >"$stamp"
say "built $bin ($(elapsed))"
