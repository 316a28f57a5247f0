# Sourced by the command-line tests (cli_*.sh): `check NAME EXPECTED_RC
# PATTERN -- command...` runs the command, and passes when it exits with
# EXPECTED_RC and its output (stdout + stderr) matches the extended regular
# expression PATTERN.  `check_done` prints the tally and sets the exit status.
# $tmp is a scratch directory removed at exit.
fail=0; n=0
check() {
  local name=$1 want=$2 pat=$3; shift 4
  n=$((n+1))
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" != "$want" ] || ! grep -qE -- "$pat" <<<"$out"; then
    echo "FAIL $name: rc=$rc (want $want), pattern '$pat' in:"; echo "$out" | head -20; fail=$((fail+1))
  else echo "ok   $name"; fi
}
check_done() {
  echo "$((n-fail)) passed, $fail failed"
  [ $fail -eq 0 ]
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
