#!/usr/bin/env bash
# A Python virtual environment with meshio and numpy for the VTK check scripts, created when
# missing (~/.cache/cfddem/py-venv, or $CFDDEM_VENV). Prints the interpreter's path.
set -euo pipefail
venv="${CFDDEM_VENV:-$HOME/.cache/cfddem/py-venv}"
if ! "$venv/bin/python" -c "import meshio, numpy" >/dev/null 2>&1; then
  rm -rf "$venv"
  mkdir -p "$(dirname "$venv")"
  if ! python3 -m venv "$venv" >&2; then
    echo "cannot create a Python virtual environment: install python3-venv (apt-get install python3-venv)" >&2
    exit 1
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check "meshio==5.3.5" "numpy<3" >&2
fi
echo "$venv/bin/python"
