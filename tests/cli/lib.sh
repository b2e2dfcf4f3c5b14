# The shared harness of the CLI tests (tests/cli/test_*.sh): counters, check,
# expect_error.  Sourced; the test prints its tally with `finish NAME`.
pass=0 fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
check() {  # check DESCRIPTION COMMAND...: passes when the command succeeds
    local what=$1; shift
    if "$@"; then ok; else bad "$what"; fi
}
# expect_error CODE PATTERN OUTPUT -- COMMAND...: the command exits CODE, prints
# exactly one line on stderr matching PATTERN, and leaves no OUTPUT file
# (OUTPUT "" when there is none to check).
expect_error() {
    local code=$1 pattern=$2 out=$3; shift 4
    local err rc
    err=$("$@" 2>&1 >/dev/null); rc=$?
    local lines; lines=$(printf '%s\n' "$err" | grep -c .)
    if [ "$rc" -ne "$code" ]; then bad "exit $rc, wanted $code: $* -> $err"; return; fi
    if [ "$lines" -ne 1 ]; then bad "$lines stderr lines, wanted 1: $* -> $err"; return; fi
    if ! printf '%s' "$err" | grep -qE -- "$pattern"; then bad "stderr '$err' lacks /$pattern/: $*"; return; fi
    if [ -n "$out" ] && [ -e "$out" ]; then bad "output $out was written: $*"; return; fi
    ok
}
# finish NAME: the closing line ("NAME: N passed, M failed") and the status.
finish() {
    echo "$1: $pass passed, $fail failed"
    [ "$fail" -eq 0 ]
}
