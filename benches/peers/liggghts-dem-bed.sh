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

die() { echo "liggghts-dem-bed: ERROR: $*" >&2; exit 1; }
log() { echo "liggghts-dem-bed: $*" >&2; }

usage="usage: $(basename "$0") NX NY NZ NSETTLE NSTEPS NP [WORKDIR]"
[[ $# -eq 6 || $# -eq 7 ]] || die "$usage"
NX=$1 NY=$2 NZ=$3 NSETTLE=$4 NSTEPS=$5 NP=$6
for v in NX NY NZ NSETTLE NSTEPS NP; do
  [[ ${!v} =~ ^[0-9]+$ && ${!v} -gt 0 ]] || die "$v must be a positive integer (got '${!v}'); $usage"
done
NEXPECT=$((NX * NY * NZ))

# --- locate repo and inputs ----------------------------------------------------
SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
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
apt_install() {  # apt_install PKG...
  command -v apt-get >/dev/null || die "apt-get not available; install $* by hand"
  local sudo=""
  [[ $EUID -eq 0 ]] || { command -v sudo >/dev/null && sudo="sudo"; } || die "not root and no sudo: install $* by hand"
  log "installing $* with apt-get"
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "$@" >&2; then
    log "apt-get install failed; running apt-get update and retrying"
    $sudo apt-get update -q >&2 || die "apt-get update failed"
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "$@" >&2 || die "apt-get install $* failed"
  fi
}
LIGGGHTS_BIN=${LIGGGHTS_BIN:-liggghts}
if ! command -v "$LIGGGHTS_BIN" >/dev/null; then
  apt_install liggghts
  command -v "$LIGGGHTS_BIN" >/dev/null || die "'$LIGGGHTS_BIN' still not found after installing liggghts"
fi
MPIRUN=${MPIRUN:-mpirun}
if [[ $NP -gt 1 ]] && ! command -v "$MPIRUN" >/dev/null; then
  apt_install openmpi-bin
  command -v "$MPIRUN" >/dev/null || die "'$MPIRUN' still not found after installing openmpi-bin"
fi
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}

run_lig() {  # run_lig LOGFILE ARGS...  (stdout/stderr -> LOGFILE.screen)
  local logfile=$1; shift
  local -a cmd
  if [[ $NP -eq 1 ]]; then
    cmd=("$LIGGGHTS_BIN")
  else
    cmd=("$MPIRUN")
    if [[ $EUID -eq 0 ]]; then
      cmd+=(--allow-run-as-root)
      export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    fi
    # shellcheck disable=SC2206
    cmd+=(-np "$NP" ${MPIRUN_ARGS:-} "$LIGGGHTS_BIN")
  fi
  cmd+=(-log "$logfile" "$@")
  log "running (in $WORKDIR): ${cmd[*]}"
  local rc=0
  (cd "$WORKDIR" && "${cmd[@]}") >"$logfile.screen" 2>&1 || rc=$?
  if [[ $rc -ne 0 ]] || grep -q '^ERROR' "$logfile.screen" "$logfile" 2>/dev/null; then
    grep -h -m5 -E '^ERROR|rror' "$logfile.screen" "$logfile" 2>/dev/null | sed 's/^/  /' >&2 || true
    tail -n 15 "$logfile.screen" | sed 's/^/  | /' >&2
    die "LIGGGHTS run failed (exit $rc); see $logfile and $logfile.screen"
  fi
}

# parse_loop LOGFILE -> "seconds procs steps atoms" from the last "Loop time of" line
parse_loop() {
  awk '/^Loop time of /{t=$4; p=$6; s=$9; n=$12} END{ if (t=="") exit 1; print t, p, s, n }' "$1"
}

# parse_contacts LOGFILE -> particle-particle contacts (pairs) at the last thermo line of the run
parse_contacts() {
  awk '$1 == "Step" { for (i = 1; i <= NF; i++) if ($i == "ncontact" || $i == "c_ncontact") k = i; inrun = 1; next }
       /^Loop time of / { inrun = 0 }
       inrun && k && $1 ~ /^[0-9]+$/ { c = $k }
       END { if (c == "") exit 1; printf "%d\n", c / 2 }' "$1"
}

warn_log() {  # report warnings / lost atoms of a log
  local n
  n=$(grep -c '^WARNING' "$1" 2>/dev/null || true)
  if [[ ${n:-0} -gt 0 ]]; then
    log "$n WARNING line(s) in $(basename "$1"), first ones:"
    grep '^WARNING' "$1" | sort | uniq -c | head -5 | sed 's/^/  /' >&2
  fi
}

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
