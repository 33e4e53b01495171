#!/usr/bin/env bash
# LIGGGHTS peer benchmark for the cfddem "dem-bed" case (docs/cases.md, "dem-bed").
#
# usage: liggghts-dem-bed.sh NX NY NZ NSETTLE NSTEPS NP [WORKDIR]
#
#   1. installs LIGGGHTS (Debian package `liggghts`) if the binary is missing;
#   2. settles an NX*NY*NZ sphere lattice for NSETTLE steps with NP ranks
#      (liggghts/dem-bed-settle.in beside this script) and caches the restart file in WORKDIR,
#      keyed by NX,NY,NZ,NSETTLE,NP and the inputs' checksum -- reruns reuse it;
#   3. runs NSTEPS timed steps on the settled bed (liggghts/dem-bed-timed.in)
#      with NP ranks (NP=1: plain `liggghts`, no mpirun);
#   4. parses the "Loop time of" line of the timed run and prints, as last line:
#      LIGGGHTS particles=<N> steps=<NSTEPS> ranks=<NP> loop_seconds=<t> particle_steps_per_second=<N*NSTEPS/t> contacts=<pairs>
#
# Both runs include liggghts/dem-bed-model.in, the contact model, walls and integrator.
#
# Environment:
#   LIGGGHTS_BIN     LIGGGHTS executable (default: liggghts)
#   MPIRUN           mpirun executable (default: mpirun)
#   MPIRUN_ARGS      extra mpirun arguments (e.g. "--oversubscribe")
#   LIGGGHTS_RESETTLE=1  ignore a cached restart and settle again
#
# WORKDIR defaults to <repo>/target/peers/liggghts; a relative WORKDIR given on
# the command line is relative to the current directory.
set -euo pipefail

PEER=liggghts-dem-bed
SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=liggghts-lib.sh
source "$SCRIPT_DIR/liggghts-lib.sh"

usage="usage: $(basename "$0") NX NY NZ NSETTLE NSTEPS NP [WORKDIR]"
[[ $# -eq 6 || $# -eq 7 ]] || die "$usage"
NX=$1 NY=$2 NZ=$3 NSETTLE=$4 NSTEPS=$5 NP=$6
for v in NX NY NZ NSETTLE NSTEPS NP; do
  [[ ${!v} =~ ^[0-9]+$ && ${!v} -gt 0 ]] || die "$v must be a positive integer (got '${!v}'); $usage"
done
NEXPECT=$((NX * NY * NZ))

# --- locate repo and inputs ----------------------------------------------------
REPO=$(git -C "$SCRIPT_DIR" rev-parse --show-toplevel 2>/dev/null) || REPO=$(cd "$SCRIPT_DIR/../.." && pwd)
INPUTS=$SCRIPT_DIR/liggghts
IN_SETTLE=$INPUTS/dem-bed-settle.in
IN_TIMED=$INPUTS/dem-bed-timed.in
IN_MODEL=$INPUTS/dem-bed-model.in
for f in "$IN_SETTLE" "$IN_TIMED" "$IN_MODEL"; do
  [[ -r $f ]] || die "LIGGGHTS input not found: $f"
done
# A settled bed is only reused by the inputs that made it.
INPUTS_ID=$(cat "$IN_SETTLE" "$IN_MODEL" | md5sum | cut -c1-8)

WORKDIR=${7:-$REPO/target/peers/liggghts}
mkdir -p "$WORKDIR" || die "cannot create WORKDIR $WORKDIR"
WORKDIR=$(cd "$WORKDIR" && pwd)

# --- make sure LIGGGHTS (and mpirun, if needed) are installed -----------------
ensure_liggghts

KEY="nx${NX}_ny${NY}_nz${NZ}_settle${NSETTLE}_np${NP}_in${INPUTS_ID}"
RESTART=$WORKDIR/bed_$KEY.restart
SETTLE_LOG=$WORKDIR/settle_$KEY.log

# --- settle (cached) -----------------------------------------------------------
exec 9>"$WORKDIR/.lock_$KEY"
if command -v flock >/dev/null; then flock 9; fi   # serialise concurrent runs on the same key
if [[ ${LIGGGHTS_RESETTLE:-0} == 1 ]]; then rm -f "$RESTART"; fi
if [[ -s $RESTART ]]; then
  log "using cached settled bed $RESTART"
else
  tmp=$WORKDIR/.tmp_$KEY.$$.restart
  rm -f "$tmp"
  log "settling $NEXPECT particles for $NSETTLE steps with $NP rank(s) (may take a while)"
  run_lig "$SETTLE_LOG" -in "$IN_SETTLE" -var nx "$NX" -var ny "$NY" -var nz "$NZ" \
          -var nsettle "$NSETTLE" -var rfile "$tmp" -var model "$IN_MODEL"
  [[ -s $tmp ]] || die "settle run did not write restart file $tmp; see $SETTLE_LOG"
  read -r st sp ss sn < <(parse_loop "$SETTLE_LOG") || die "no 'Loop time of' line in $SETTLE_LOG"
  warn_log "$SETTLE_LOG"
  [[ $sn -eq $NEXPECT ]] || log "WARNING: settled bed has $sn atoms, expected $NEXPECT (lost atoms?)"
  log "settle done: $sn atoms, $ss steps in $st s on $sp procs, $(parse_contacts "$SETTLE_LOG" || echo '?') contacts"
  mv -f "$tmp" "$RESTART"
fi

# --- timed run -----------------------------------------------------------------
TIMED_LOG=$WORKDIR/timed_${KEY}_steps${NSTEPS}.log
rm -f "$TIMED_LOG"
run_lig "$TIMED_LOG" -in "$IN_TIMED" -var rfile "$RESTART" -var nsteps "$NSTEPS" -var model "$IN_MODEL"
read -r t p s n < <(parse_loop "$TIMED_LOG") || die "no 'Loop time of' line in $TIMED_LOG"
warn_log "$TIMED_LOG"
[[ $p -eq $NP ]] || die "timed run used $p procs, expected $NP"
[[ $s -eq $NSTEPS ]] || die "timed run did $s steps, expected $NSTEPS"
[[ $n -eq $NEXPECT ]] || log "WARNING: timed run has $n atoms, expected $NEXPECT (lost atoms?)"
awk -v t="$t" 'BEGIN{ exit !(t > 0) }' || die "non-positive loop time '$t' in $TIMED_LOG"
VERSION=$(grep -m1 -o 'LIGGGHTS (Version[^)]*)' "$TIMED_LOG.screen" "$TIMED_LOG" 2>/dev/null | head -1 | sed 's/^[^:]*://' || true)
log "${VERSION:-LIGGGHTS version unknown}; logs: $TIMED_LOG"
pss=$(awk -v n="$n" -v s="$NSTEPS" -v t="$t" 'BEGIN{ printf "%.6g", n * s / t }')
contacts=$(parse_contacts "$TIMED_LOG") || contacts=unknown
echo "LIGGGHTS particles=$n steps=$NSTEPS ranks=$NP loop_seconds=$t particle_steps_per_second=$pss contacts=$contacts"
