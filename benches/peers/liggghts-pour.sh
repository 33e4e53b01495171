#!/usr/bin/env bash
# LIGGGHTS peer benchmark for the cfddem "pour" case (docs/cases.md, "pour").
#
# usage: liggghts-pour.sh NX NY NZ NSTEPS NP [WORKDIR]
#
#   1. installs LIGGGHTS (Debian package `liggghts`) if the binary is missing;
#   2. builds an NX*NY*NZ sphere lattice of spacing 2 d nearly at rest and lets it fall for
#      NSTEPS steps with NP ranks (liggghts/pour.in beside this script, which includes
#      liggghts/dem-bed-model.in; NP=1: plain `liggghts`, no mpirun);
#   3. parses the "Loop time of" line (the NSTEPS steps from release, setup not counted) and
#      prints, as last line:
#      LIGGGHTS particles=<N> steps=<NSTEPS> ranks=<NP> loop_seconds=<t> particle_steps_per_second=<N*NSTEPS/t> contacts=<pairs> mean_z=<m> builds=<neighbour-list builds>
#
# Environment: LIGGGHTS_BIN, MPIRUN, MPIRUN_ARGS, OMP_NUM_THREADS as liggghts-dem-bed.sh.
#
# WORKDIR defaults to <repo>/target/peers/liggghts; a relative WORKDIR given on
# the command line is relative to the current directory.
set -euo pipefail

PEER=liggghts-pour
SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=liggghts-lib.sh
source "$SCRIPT_DIR/liggghts-lib.sh"

usage="usage: $(basename "$0") NX NY NZ NSTEPS NP [WORKDIR]"
[[ $# -eq 5 || $# -eq 6 ]] || die "$usage"
NX=$1 NY=$2 NZ=$3 NSTEPS=$4 NP=$5
for v in NX NY NZ NSTEPS NP; do
  [[ ${!v} =~ ^[0-9]+$ && ${!v} -gt 0 ]] || die "$v must be a positive integer (got '${!v}'); $usage"
done
NEXPECT=$((NX * NY * NZ))

REPO=$(git -C "$SCRIPT_DIR" rev-parse --show-toplevel 2>/dev/null) || REPO=$(cd "$SCRIPT_DIR/../.." && pwd)
IN_POUR=$SCRIPT_DIR/liggghts/pour.in
IN_MODEL=$SCRIPT_DIR/liggghts/dem-bed-model.in
for f in "$IN_POUR" "$IN_MODEL"; do
  [[ -r $f ]] || die "LIGGGHTS input not found: $f"
done

WORKDIR=${6:-$REPO/target/peers/liggghts}
mkdir -p "$WORKDIR" || die "cannot create WORKDIR $WORKDIR"
WORKDIR=$(cd "$WORKDIR" && pwd)

ensure_liggghts

LOG=$WORKDIR/pour_nx${NX}_ny${NY}_nz${NZ}_steps${NSTEPS}_np${NP}.log
rm -f "$LOG"
run_lig "$LOG" -in "$IN_POUR" -var nx "$NX" -var ny "$NY" -var nz "$NZ" \
        -var nsteps "$NSTEPS" -var model "$IN_MODEL"
read -r t p s n < <(parse_loop "$LOG") || die "no 'Loop time of' line in $LOG"
warn_log "$LOG"
[[ $p -eq $NP ]] || die "the run used $p procs, expected $NP"
[[ $s -eq $NSTEPS ]] || die "the run did $s steps, expected $NSTEPS"
[[ $n -eq $NEXPECT ]] || log "WARNING: the run ends with $n atoms, expected $NEXPECT (lost atoms?)"
awk -v t="$t" 'BEGIN{ exit !(t > 0) }' || die "non-positive loop time '$t' in $LOG"
VERSION=$(grep -m1 -o 'LIGGGHTS (Version[^)]*)' "$LOG.screen" "$LOG" 2>/dev/null | head -1 | sed 's/^[^:]*://' || true)
log "${VERSION:-LIGGGHTS version unknown}; log: $LOG"
pss=$(awk -v n="$n" -v s="$NSTEPS" -v t="$t" 'BEGIN{ printf "%.6g", n * s / t }')
contacts=$(parse_contacts "$LOG") || contacts=unknown
mean_z=$(parse_column "$LOG" zmean) || mean_z=unknown
builds=$(awk '/^Neighbor list builds = /{b=$5} END{ if (b == "") exit 1; print b }' "$LOG") || builds=unknown
echo "LIGGGHTS particles=$n steps=$NSTEPS ranks=$NP loop_seconds=$t particle_steps_per_second=$pss contacts=$contacts mean_z=$mean_z builds=$builds"
