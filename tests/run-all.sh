#!/usr/bin/env bash
# Every test of cfddem, on a fresh Debian 12 machine: installs what the tests need, builds in
# release mode (the physics tests run 10^5-step simulations) and runs the whole suite.
# Safe to rerun. `.ci/run` calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v cc >/dev/null 2>&1 || need_apt+=(build-essential)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3)
# The meshio checks (tests/suite/compare.rs) run in a virtual environment: Debian splits venv out.
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || need_apt+=(python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y "${need_apt[@]}" || { apt-get update && apt-get install -y "${need_apt[@]}"; }
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "cargo is missing: install the Rust toolchain (https://rustup.rs) and rerun" >&2
  exit 1
fi

cargo build --release --locked 2>/dev/null || cargo build --release

# Debian's OpenFOAM v1912 with its headers (install.sh) and cfddemFoam linked to the bridge library
# (build.sh), for tests/suite/openfoam_solver.rs. Both skip what is done. Measured on the 2-core machine:
# from nothing about 32 s to install (apt-get install openfoam 16 s, source tarball 2 s, extract
# src/ + wmake/ 7 s, lnInclude 7 s) and 30-36 s to compile and link the solver; rerun: under 1 s.
adapters/openfoam/build.sh
cargo test --release -- --test-threads=1
