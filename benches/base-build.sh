# Sourced by pairs.sh, bits.sh and series-bits.sh: `build_base COMMIT` builds this checkout's
# cfddem and COMMIT's (in the git worktree target/pairs/<commit>, its own target directory) and
# sets `rev` (the full hash), `work` (target/pairs) and `base_bin` (COMMIT's cfddem).
build_base() {
  rev=$(git rev-parse --verify "$1^{commit}") || { echo "not a commit: $1" >&2; exit 1; }
  work=target/pairs
  mkdir -p "$work"
  local tree="$work/$rev"
  if [ ! -x "$tree/target/release/cfddem" ]; then
    [ -d "$tree" ] || git worktree add --detach "$tree" "$rev" >/dev/null
    (cd "$tree" && cargo build --release --bin cfddem >&2)
  fi
  cargo build --release --bin cfddem >&2
  base_bin="$tree/target/release/cfddem"
}
