#!/usr/bin/env bash
# Installs Debian's OpenFOAM (v1912) and the headers cfddemFoam compiles against.
#
# Debian packages the OpenFOAM binaries and libraries but no headers; the headers come from Debian's
# source package of the SAME version (so they match the packaged ABI), fetched with a private apt
# configuration that leaves the machine's own package lists untouched. Only src/ and wmake/ are
# extracted, into a cache outside the repository, and the lnInclude link folders are made with
# wmake's own shell script (no compiled wmake needed).
#
# Idempotent: every stage checks whether it is done and skips itself; no hand step.
# Prints one line per stage. Environment: CFDDEM_CACHE (default ~/.cache/cfddem).
set -euo pipefail

cache="${CFDDEM_CACHE:-$HOME/.cache/cfddem}"
of_dir="$cache/openfoam-v1912"
export DEBIAN_FRONTEND=noninteractive

say() { printf 'openfoam install: %s\n' "$*"; }
t0=$(date +%s)
elapsed() { echo "$(($(date +%s) - t0)) s"; }

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# 1. The binaries and libraries. The openfoam package depends on mpi-default-bin (Open MPI), so
#    mpirun comes with it; openmpi-bin is named explicitly only if it is still missing.
pkgs=()
dpkg-query -W -f='${Status}' openfoam 2>/dev/null | grep -q 'install ok installed' || pkgs+=(openfoam)
command -v mpirun >/dev/null 2>&1 || pkgs+=(openmpi-bin)
if [ ${#pkgs[@]} -gt 0 ]; then
  say "apt-get install ${pkgs[*]}"
  as_root apt-get install -y -q "${pkgs[@]}" >/dev/null ||
    { as_root apt-get update -q >/dev/null && as_root apt-get install -y -q "${pkgs[@]}" >/dev/null; }
  say "installed ${pkgs[*]} ($(elapsed))"
else
  say "openfoam $(dpkg-query -W -f='${Version}' openfoam) and mpirun already installed"
fi

# The source version of the installed binary package (a binNMU like 1912.200626-1+b1 is built
# from source 1912.200626-1).
src_ver=$(dpkg-query -W -f='${source:Version}' openfoam)
upstream=${src_ver%-*}
tarball="openfoam_${upstream}.orig.tar.bz2"
top="openfoam-OpenFOAM-v1912.${upstream#*.}"
mkdir -p "$of_dir"

# 2. The source tarball, through a private apt configuration: a deb-src entry with the same
#    URIs, suite and keyring as the machine's own Debian entry, its own lists directory, and
#    the machine's sources.list / sources.list.d ignored.
if [ -f "$of_dir/src/OpenFOAM/Make/files" ] && [ -f "$of_dir/wmake/wmakeLnInclude" ]; then
  say "sources already extracted in $of_dir"
else
  if [ ! -s "$cache/$tarball" ]; then
    apt_dir="$cache/apt"
    mkdir -p "$apt_dir/lists/partial"
    uri=$(awk '/^URIs:/ && $2 ~ /debian\/?$/ {print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
    [ -n "$uri" ] || uri=$(awk '$1 == "deb" && $0 ~ /debian\/? bookworm / {for (i = 2; i <= NF; i++) if ($i ~ /^http/) {print $i; exit}}' /etc/apt/sources.list 2>/dev/null || true)
    [ -n "$uri" ] || uri="http://deb.debian.org/debian"
    cat >"$apt_dir/sources.list" <<SRC
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $uri bookworm main
SRC
    apt_opts=(-o "Dir::Etc::SourceList=$apt_dir/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
      -o "Dir::State::Lists=$apt_dir/lists" -o "APT::Sandbox::User=root")
    say "fetching Debian source openfoam $src_ver from $uri (private apt config in $apt_dir)"
    apt-get "${apt_opts[@]}" update -q >/dev/null
    (cd "$cache" && apt-get "${apt_opts[@]}" source --download-only -q "openfoam=$src_ver" >/dev/null)
    [ -s "$cache/$tarball" ] || { echo "openfoam install: $tarball was not downloaded" >&2; exit 1; }
    rm -f "$cache"/openfoam_*.dsc "$cache"/openfoam_*.debian.tar.*
    say "downloaded $tarball ($(du -h "$cache/$tarball" | cut -f1), $(elapsed))"
  else
    say "$tarball already downloaded"
  fi
  # 3. Only what a solver build needs: the library sources (headers) and wmake's scripts.
  say "extracting src/ and wmake/ into $of_dir"
  tmp="$of_dir.partial"
  rm -rf "$tmp" && mkdir -p "$tmp"
  tar -xjf "$cache/$tarball" -C "$tmp" --strip-components=1 "$top/src" "$top/wmake"
  rm -rf "$of_dir/src" "$of_dir/wmake" "$of_dir/.lnInclude-done"
  mv "$tmp/src" "$tmp/wmake" "$of_dir/" && rmdir "$tmp"
  say "extracted ($(du -sh "$of_dir" | cut -f1), $(elapsed))"
fi

# 4. The lnInclude folders of the libraries a pimple-type solver includes. wmakeLnInclude -u only
#    updates, so rerunning is cheap, but a stamp file skips even that.
libs=(OpenFOAM OSspecific/POSIX finiteVolume meshTools sampling TurbulenceModels/turbulenceModels
  TurbulenceModels/incompressible dynamicMesh dynamicFvMesh fvOptions transportModels/incompressible)
stamp="$of_dir/.lnInclude-done"
have_all=yes
for lib in "${libs[@]}"; do [ -d "$of_dir/src/$lib/lnInclude" ] || have_all=no; done
if [ "$have_all" = yes ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "${libs[*]}" ]; then
  say "lnInclude folders already built"
else
  say "building lnInclude folders for ${#libs[@]} libraries"
  for lib in "${libs[@]}"; do
    (cd "$of_dir" && WM_PROJECT_DIR="$of_dir" sh wmake/wmakeLnInclude -u "src/$lib" >/dev/null 2>&1)
  done
  echo "${libs[*]}" >"$stamp"
  say "lnInclude folders built ($(elapsed))"
fi
say "done: headers in $of_dir/src ($(elapsed))"
