#!/usr/bin/env bash
# Nothing already written is lost: --force with files hyservo did not write, a second writer,
# SIGINT, SIGTERM and SIGKILL during a run, a second batch and a second shard writer.
#   results_folder_cli.sh PATH/TO/hyservo SOURCE_DIR
set -u
bin="$1"
src="$2"
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # check DESCRIPTION COMMAND...
  local what="$1"
  shift
  if "$@"; then passes=$((passes + 1)); else
    echo "FAIL: $what"
    failures=$((failures + 1))
  fi
}
scenario="$src/scenarios/consistent-case1.toml"
quick=(--controller pid --every 1000 --quiet)
long=(--no-series --quiet --set simulation.horizon_s=100000)  # minutes: stopped by the test
# Waits until a writer's staging folder appears in $1 (the run is under way).
wait_staging() {
  for _ in $(seq 600); do
    if ls -A "$1" 2>/dev/null | grep -q 'staging-'; then return 0; fi
    sleep 0.05
  done
  return 1
}
leftovers() { ls -A "$1" | grep -E '\.tmp[0-9]+$|staging-' || true; }

# The issue's case: --force keeps what hyservo did not write.
mkdir -p "$tmp/o/figures" && echo a >"$tmp/o/mine.csv" && echo x >"$tmp/o/figures/p.png"
"$bin" run "$scenario" "${quick[@]}" --out "$tmp/o" --force >/dev/null 2>&1
check "--force: exit 0" test $? -eq 0
check "--force keeps the user's CSV" test "$(cat "$tmp/o/mine.csv")" = a
check "--force keeps the user's figures" test "$(cat "$tmp/o/figures/p.png")" = x
check "the run is in place" test -s "$tmp/o/pid.csv" -a -s "$tmp/o/summary.json"
cp "$tmp/o/summary.json" "$tmp/summary.before"

# A second writer is refused at once, naming the first; a signal stops the first with 130/143
# and leaves the earlier run as it was, with no temporaries.
for sig in INT TERM; do
  "$bin" run "$scenario" "${long[@]}" --out "$tmp/o" --force >"$tmp/first.out" 2>&1 &
  first=$!
  check "SIG$sig: the long run started" wait_staging "$tmp/o"
  "$bin" run "$scenario" "${quick[@]}" --out "$tmp/o" --force >"$tmp/second.out" 2>&1
  check "SIG$sig: second writer exit 2" test $? -eq 2
  check "SIG$sig: second writer names the holder" grep -q "being written by another hyservo (PID $first, hyservo run)" "$tmp/second.out"
  kill -"$sig" "$first"
  wait "$first"
  code=$?
  expected=$([ "$sig" = INT ] && echo 130 || echo 143)
  check "SIG$sig: exit $expected (got $code)" test "$code" -eq "$expected"
  check "SIG$sig: says so" grep -q "interrupted by SIG$sig" "$tmp/first.out"
  check "SIG$sig: the earlier run untouched" cmp -s "$tmp/o/summary.json" "$tmp/summary.before"
  check "SIG$sig: no temporaries or staging left" test -z "$(leftovers "$tmp/o")"
done

# SIGKILL leaves the staging folder; the next writer removes it (its PID is dead).
"$bin" run "$scenario" "${long[@]}" --out "$tmp/o" --force >/dev/null 2>&1 &
first=$!
check "SIGKILL: the long run started" wait_staging "$tmp/o"
kill -KILL "$first"
wait "$first" 2>/dev/null
check "SIGKILL: its staging folder is left" test -n "$(leftovers "$tmp/o")"
check "SIGKILL: the earlier run untouched" cmp -s "$tmp/o/summary.json" "$tmp/summary.before"
"$bin" run "$scenario" "${quick[@]}" --out "$tmp/o" --force >/dev/null 2>&1
check "after SIGKILL: the next run succeeds" test $? -eq 0
check "after SIGKILL: the leftover is removed" test -z "$(leftovers "$tmp/o")"

# A rerun refused for bad input changes nothing.
cp "$tmp/o/pid.csv" "$tmp/pid.before"
"$bin" run "$scenario" "${quick[@]}" --out "$tmp/o" --force --set plant.mass_kg=-1 >/dev/null 2>&1
check "refused rerun: exit 2" test $? -eq 2
check "refused rerun: the earlier run untouched" cmp -s "$tmp/o/pid.csv" "$tmp/pid.before"

# batch: a second writer of the same file is refused; SIGINT leaves the earlier file.
"$bin" batch "$scenario" --grid plant.mass_kg=20,30 --controller pid --out "$tmp/b.csv" >/dev/null 2>&1
cp "$tmp/b.csv" "$tmp/b.before"
"$bin" batch "$scenario" --grid plant.mass_kg=20,22,24,26,28,30,32,34 --grid simulation.horizon_s=400 \
  --controller pid --out "$tmp/b.csv" --force >/dev/null 2>&1 &
first=$!
check "batch: the long batch started" wait_staging "$tmp"
"$bin" batch "$scenario" --grid plant.mass_kg=20 --controller pid --out "$tmp/b.csv" --force >"$tmp/second.out" 2>&1
check "batch: second writer exit 2" test $? -eq 2
check "batch: second writer names the holder" grep -q "PID $first, hyservo batch" "$tmp/second.out"
kill -INT "$first"
wait "$first"
check "batch: SIGINT exit 130" test $? -eq 130
check "batch: the earlier file untouched" cmp -s "$tmp/b.csv" "$tmp/b.before"

# A signal while the results are written (after the last period) discards them too: exit 130 and
# nothing presented. A study's samples.csv and excite's rows once went on into place, exit 0.
wait_file() {  # wait_file PATTERN: until a file matching the glob PATTERN exists (60 s at most)
  for _ in $(seq 6000); do
    if compgen -G "$1" >/dev/null; then return 0; fi
    sleep 0.01
  done
  return 1
}
# stopped_while_writing NAME PATTERN COMMAND...: COMMAND in the background, SIGINT once a file
# matching PATTERN (its temporary) exists; it must exit 130.
stopped_while_writing() {
  local name="$1" pattern="$2"
  shift 2
  "$@" >"$tmp/$name.out" 2>&1 &
  local pid=$!
  check "$name: its results being written" wait_file "$pattern"
  kill -INT "$pid"
  wait "$pid"
  check "$name stopped while writing: exit 130" test $? -eq 130
}
sed 's/^horizon_s = .*/horizon_s = 0.002/' "$src/scenarios/robust-case1.toml" >"$tmp/tiny.toml"
stopped_while_writing montecarlo "$tmp/mcw/.hyservo.staging-*/.samples.csv.*" "$bin" montecarlo \
  "$tmp/tiny.toml" --samples 100000 --controller srise,rise,pid --threads 1 --out "$tmp/mcw" --quiet
check "montecarlo stopped while writing: no result in the folder" \
  test -z "$(ls "$tmp/mcw")" -a -z "$(leftovers "$tmp/mcw")"
stopped_while_writing excite "$tmp/.ex.csv.*" "$bin" excite "$src/scenarios/robust-case1.toml" \
  --respond --duration-s 100 --out "$tmp/ex.csv"
check "excite stopped while writing: no file, no temporary" \
  test ! -e "$tmp/ex.csv" -a -z "$(ls -A "$tmp" | grep '^\.ex\.csv')"

# Two excites of one --out at once: one writes it, the other is refused (before, or at its move:
# the later rename replaced the earlier file, and both said "wrote").
"$bin" excite --duration-s 20 --seed 1 --out "$tmp/race.csv" >"$tmp/race1.out" 2>&1 &
first=$!
"$bin" excite --duration-s 20 --seed 2 --out "$tmp/race.csv" >"$tmp/race2.out" 2>&1
second=$?
wait "$first"
firstcode=$?
check "excite race: exactly one wrote (exits $firstcode, $second)" \
  test $((firstcode == 0)) -ne $((second == 0))
winner=$([ "$firstcode" -eq 0 ] && echo 1 || echo 2)
"$bin" excite --duration-s 20 --seed "$winner" --out "$tmp/race-ref.csv" >/dev/null 2>&1
check "excite race: the file is the winner's whole" cmp -s "$tmp/race.csv" "$tmp/race-ref.csv"
check "excite race: no temporary left" test -z "$(ls -A "$tmp" | grep '^\.race')"

# batch --out DIR/ (or an existing folder): refused with exit 2, nothing made there.
mkdir -p "$tmp/bdir"
"$bin" batch "$scenario" --grid plant.mass_kg=20 --controller pid --out "$tmp/bdir/" >"$tmp/bdir.out" 2>&1
check "batch --out DIR/: exit 2" test $? -eq 2
check "batch --out DIR/: says it is a folder" grep -q "is a folder; a batch writes one CSV file" "$tmp/bdir.out"
"$bin" batch "$scenario" --grid plant.mass_kg=20 --controller pid --out "$tmp/bdir" >/dev/null 2>&1
check "batch --out DIR: exit 2" test $? -eq 2
check "batch --out DIR: nothing left in the folder" test -z "$(ls -A "$tmp/bdir")"

# check: interrupted part way, it prints no verdict (they would come from half-done suprema).
sed 's/^horizon_s = 20.0 .*/horizon_s = 2000.0/' "$scenario" >"$tmp/long.toml"
"$bin" check "$tmp/long.toml" >"$tmp/check.out" 2>"$tmp/check.err" &
checker=$!
sleep 0.5
kill -INT "$checker"
wait "$checker"
check "check: SIGINT exit 130" test $? -eq 130
check "check: no verdict printed" test ! -s "$tmp/check.out"

# Past a file-size limit (ulimit -f): a clean failure naming the file and the reason, nothing left
# behind (the process died by SIGXFSZ, exit 153, with no message and its staging folder).
mkdir -p "$tmp/fsize"
# A CSV that cannot fit under the limit even at two bytes a value is refused before the run.
(ulimit -f 200; "$bin" run "$scenario" --out "$tmp/fsize/r" --quiet --every 1) >"$tmp/fsize.out" 2>&1
check "ulimit -f: a CSV that cannot fit: exit 1" test $? -eq 1
check "ulimit -f: refused before the run, naming the file and the limit" grep -q "srise.csv needs at least 2.4 MB (100001 samples x 12 columns, two bytes a value), more than the file-size limit (ulimit -f) of 0.205 MB" "$tmp/fsize.out"
check "ulimit -f: refused: nothing left" test -z "$(leftovers "$tmp/fsize/r")"
# One that passes the pre-flight and then meets the limit while it is written.
(ulimit -f 200; "$bin" run "$scenario" --out "$tmp/fsize/r" --quiet --every 20) >"$tmp/fsize.out" 2>&1
check "ulimit -f: run exits 1" test $? -eq 1
check "ulimit -f: run names the file and the reason" grep -q "srise.csv: write failed: File too large" "$tmp/fsize.out"
check "ulimit -f: no staging folder or temporary left" test -z "$(leftovers "$tmp/fsize/r")"
(ulimit -f 50; "$bin" batch "$scenario" --grid plant.mass_kg=20:40:200 --out "$tmp/fsize/b.csv") >"$tmp/fsize.out" 2>&1
check "ulimit -f: batch exits 1 naming the file" grep -q "b.csv: write failed: File too large" "$tmp/fsize.out"
check "ulimit -f: batch leaves nothing" test -z "$(leftovers "$tmp/fsize")" -a ! -e "$tmp/fsize/b.csv"
(ulimit -f 100; "$bin" export-fmu --controller srise --out "$tmp/fsize/fmu") >"$tmp/fsize.out" 2>&1
check "ulimit -f: export-fmu exits 1" test $? -eq 1
check "ulimit -f: export-fmu names the reason" grep -q "File too large" "$tmp/fsize.out"
check "ulimit -f: export-fmu leaves no temporary" test -z "$(ls -A "$tmp/fsize/fmu")"
# benchmark: stopped by SIGINT in its third step, started again, it keeps the first two steps
# (redoes the third, runs the fourth) and ends with the scorecard of an uninterrupted run, byte
# for byte.
sed -e "s|\.\./\.\./scenarios/|$src/scenarios/|" -e 's/^samples = 24$/samples = 300/' \
  -e '/^scenario = "tuned:tune"$/{n;d}' "$src/tests/data/benchmark-short.toml" >"$tmp/suite.toml"
check "the long-third suite differs from the short one in its third step" \
  grep -q '^samples = 300$' "$tmp/suite.toml"
"$bin" benchmark "$tmp/suite.toml" --out "$tmp/bench-whole" --quiet >/dev/null 2>&1
check "benchmark: the uninterrupted suite" test $? -eq 0
"$bin" benchmark "$tmp/suite.toml" --out "$tmp/bench" --quiet >"$tmp/bench.out" 2>&1 &
first=$!
for _ in $(seq 1200); do
  [ -e "$tmp/bench/steps/tune/result.json" ] && break
  sleep 0.05
done
kill -INT "$first"
wait "$first"
check "benchmark: SIGINT in the third step, exit 130" test $? -eq 130
check "benchmark: the third step left no result" test ! -e "$tmp/bench/steps/robust/result.json"
check "benchmark: nor a staging folder" test -z "$(leftovers "$tmp/bench/steps/robust" 2>/dev/null)"
check "benchmark: no scorecard" test ! -e "$tmp/bench/scorecard.json"
check "benchmark: the fourth step not begun" test ! -e "$tmp/bench/steps/masses"
"$bin" benchmark "$tmp/suite.toml" --out "$tmp/bench" --quiet >"$tmp/bench.out" 2>&1
check "benchmark: started again, exit 0" test $? -eq 0
check "benchmark: the first two steps kept" grep -q "(steps: 2 run, 2 kept)" "$tmp/bench.out"
check "benchmark: the same scorecard.json" cmp -s "$tmp/bench/scorecard.json" "$tmp/bench-whole/scorecard.json"
check "benchmark: the same scorecard.md" cmp -s "$tmp/bench/scorecard.md" "$tmp/bench-whole/scorecard.md"

# Out of memory (ulimit -v; skipped where the binary cannot start under it, as with ASan).
if (ulimit -v 400000; "$bin" --version) >/dev/null 2>&1; then
  (ulimit -v 400000; "$bin" run "$scenario" --out "$tmp/vmem" --format mat --controller srise \
    --set simulation.horizon_s=2000 --every 1 --quiet) >"$tmp/vmem.out" 2>&1
  check "ulimit -v: exit 1" test $? -eq 1
  check "ulimit -v: says out of memory" grep -q "hyservo run: out of memory (std::bad_alloc); the output folder is as it was" "$tmp/vmem.out"
  check "ulimit -v: nothing left" test -z "$(leftovers "$tmp/vmem")"
fi

echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
