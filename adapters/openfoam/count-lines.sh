#!/bin/sh
# Prints the number of code lines of cfddemFoam/*.C and *.H: blank lines, // lines and /* ... */
# blocks are not counted. tests/suite/openfoam_solver.rs counts the same way and fails at 600.
here="$(dirname "$0")"
awk '
    inc { if (/\*\//) inc = 0; next }
    /^[ \t]*$/ || /^[ \t]*\/\// { next }
    /^[ \t]*\/\*/ { if (!/\*\//) inc = 1; next }
    { n++ }
    END { print n + 0 }
' "$here"/cfddemFoam/*.C "$here"/cfddemFoam/*.H
