# The helpers of the command-line end-to-end tests (cli_test.sh, cli_studies_test.sh):
#   source cli_lib.sh PATH/TO/hyservo SOURCE_DIR
# sets bin, src and a temporary folder tmp (removed at exit); check and expect_exit count
# passes and failures; finish prints them and fails when any case failed.
set -u
bin="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0

check() {  # check DESCRIPTION COMMAND...: the command must succeed
  local what="$1"
  shift
  if "$@"; then
    passes=$((passes + 1))
  else
    echo "FAIL: $what"
    failures=$((failures + 1))
  fi
}

expect_exit() {  # expect_exit CODE DESCRIPTION COMMAND...; stdout+stderr in $tmp/out
  local code="$1" what="$2"
  shift 2
  "$@" >"$tmp/out" 2>&1
  local got=$?
  if [ "$got" -ne "$code" ]; then
    echo "FAIL: $what: exit $got, expected $code"
    sed 's/^/    /' "$tmp/out" | head -20
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

finish() {
  echo "$passes passed, $failures failed"
  [ "$failures" -eq 0 ]
}
