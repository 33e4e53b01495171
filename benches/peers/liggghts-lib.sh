# Shared by the LIGGGHTS peer scripts (liggghts-dem-bed.sh, liggghts-pour.sh): sourced, not run.
# The caller sets PEER (its name, for messages), NP (ranks) and WORKDIR (where LIGGGHTS runs),
# then calls ensure_liggghts.

die() { echo "$PEER: ERROR: $*" >&2; exit 1; }
log() { echo "$PEER: $*" >&2; }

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

# LIGGGHTS (and mpirun, if NP > 1) from Debian's packages if missing.
ensure_liggghts() {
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
}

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

# parse_column LOGFILE NAME -> the column NAME (or c_NAME) of the last thermo line of the last run
parse_column() {
  awk -v name="$2" '$1 == "Step" { k = 0; for (i = 1; i <= NF; i++) if ($i == name || $i == "c_" name) k = i; inrun = 1; next }
       /^Loop time of / { inrun = 0 }
       inrun && k && $1 ~ /^[0-9]+$/ { c = $k }
       END { if (c == "") exit 1; print c }' "$1"
}

# parse_contacts LOGFILE -> particle-particle contacts (pairs) at the last thermo line of the run
parse_contacts() {
  local c
  c=$(parse_column "$1" ncontact) || return 1
  awk -v c="$c" 'BEGIN { printf "%d\n", c / 2 }'
}

warn_log() {  # report warnings / lost atoms of a log
  local n
  n=$(grep -c '^WARNING' "$1" 2>/dev/null || true)
  if [[ ${n:-0} -gt 0 ]]; then
    log "$n WARNING line(s) in $(basename "$1"), first ones:"
    grep '^WARNING' "$1" | sort | uniq -c | head -5 | sed 's/^/  /' >&2
  fi
}
