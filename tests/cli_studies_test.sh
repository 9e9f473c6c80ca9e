#!/usr/bin/env bash
# End-to-end test of the hyservo command: montecarlo, merge, tune, export-fmu, benchmark, the
# registries and plugins, and the readers on foreign files (exit codes, files written,
# messages); help, run, check, batch and bad input are in cli_test.sh.
#   cli_studies_test.sh PATH/TO/hyservo SOURCE_DIR
source "$(dirname "$0")/cli_lib.sh" "$@"

# hyservo montecarlo / merge / run --sample: a short version of the robustness scenario.
sed 's/^horizon_s = 20.0  *# "0-20 s"/horizon_s = 3.0 # shortened/' "$src/scenarios/robust-case1.toml" >"$tmp/robust.toml"
check "short robust scenario written" grep -q "^horizon_s = 3.0 # shortened" "$tmp/robust.toml"
expect_exit 0 "montecarlo" "$bin" montecarlo "$tmp/robust.toml" --samples 6 --seed 3 --threads 2 --out "$tmp/mc"
check "montecarlo prints the table" grep -q "^srise  *6  *0" "$tmp/out"
check "montecarlo writes montecarlo.json" grep -q '"replay_worst"' "$tmp/mc/montecarlo.json"
check "montecarlo off a terminal: one progress line at the end" grep -q "^montecarlo: 36 runs in .* runs/s)" "$tmp/out"
expect_exit 0 "montecarlo --progress" "$bin" montecarlo "$tmp/robust.toml" --samples 6 --seed 3 --threads 2 --out "$tmp/mc-p" --progress
check "--progress shows runs, rate and time left" grep -q "montecarlo: 36/36 runs, [0-9]* runs/s, [0-9]* s left" "$tmp/out"
expect_exit 0 "montecarlo --quiet" "$bin" montecarlo "$tmp/robust.toml" --samples 6 --seed 3 --out "$tmp/mc-q" --quiet
check "--quiet prints nothing" test ! -s "$tmp/out"
check "samples.csv: header and 6 samples x 6 controllers" test "$(wc -l <"$tmp/mc/samples.csv")" -eq 37
# A study whose results cannot fit (here under a 2 GB address-space limit) is refused before
# anything is drawn or created; it once drew until std::bad_alloc, exit 1. Not under the
# sanitizers, whose shadow memory does not start within such a limit.
if ldd "$bin" | grep -q -E 'lib(asan|tsan|msan)\.so'; then
  echo "skipped under the sanitizers: montecarlo under ulimit -v"
else
  expect_exit 2 "montecarlo too large for memory" sh -c "ulimit -v 2000000; exec '$bin' \
    montecarlo '$tmp/robust.toml' --samples 1000000 --out '$tmp/mc-huge'"
  check "the refusal says how much and what to do" grep -q \
    "1000000 samples x 6 controllers hold [0-9.]* GB of results in memory .*(--shard I/N)" "$tmp/out"
  check "no folder made for the refused study" test ! -e "$tmp/mc-huge"
fi
for i in 1 2 3; do
  expect_exit 0 "montecarlo shard $i/3" "$bin" montecarlo "$tmp/robust.toml" --samples 6 --seed 3 --threads 1 --shard $i/3 --out "$tmp/parts"
done
check "shards write partials" test -s "$tmp/parts/partial-2-of-3.json"
expect_exit 0 "merge" "$bin" merge "$tmp/parts/partial-3-of-3.json" "$tmp/parts/partial-1-of-3.json" "$tmp/parts/partial-2-of-3.json" --out "$tmp/merged"
check "merged montecarlo.json = one run's, bitwise" cmp -s "$tmp/mc/montecarlo.json" "$tmp/merged/montecarlo.json"
check "merged samples.csv = one run's, bitwise" cmp -s "$tmp/mc/samples.csv" "$tmp/merged/samples.csv"
check "merge prints its summary" grep -q "wrote .*montecarlo.json" "$tmp/out"
expect_exit 0 "merge --quiet" "$bin" merge "$tmp/parts/partial-1-of-3.json" "$tmp/parts/partial-2-of-3.json" "$tmp/parts/partial-3-of-3.json" --out "$tmp/merged-quiet" --quiet
check "merge --quiet prints nothing" test ! -s "$tmp/out"
check "merge --quiet writes the same files" cmp -s "$tmp/merged/samples.csv" "$tmp/merged-quiet/samples.csv"
/usr/bin/python3 -c "
import json
j = json.load(open('$tmp/parts/partial-2-of-3.json'))
j['draws'][0]['truth']['mass_kg'] *= 1.01
json.dump(j, open('$tmp/edited-2-of-3.json', 'w'))"
expect_exit 2 "merge with an edited draw" "$bin" merge "$tmp/parts/partial-1-of-3.json" "$tmp/edited-2-of-3.json" "$tmp/parts/partial-3-of-3.json" --out "$tmp/merged3"
check "merge names the edited draw" grep -q "sample 2: the recorded draw differs .* in truth.mass_kg" "$tmp/out"
expect_exit 2 "merge against another scenario" "$bin" merge "$tmp/parts/partial-1-of-3.json" "$tmp/parts/partial-2-of-3.json" "$tmp/parts/partial-3-of-3.json" --scenario "$src/scenarios/robust-case1.toml" --out "$tmp/merged3"
check "merge says it is not the study's scenario" grep -q "is not the study's scenario" "$tmp/out"
expect_exit 2 "merge of a folder" "$bin" merge "$tmp/parts" --out "$tmp/merged-folder"
check "merge says it is a folder" grep -q "parts: is a folder, not a partial result" "$tmp/out"
expect_exit 2 "merge of /dev/zero" "$bin" merge /dev/zero --out "$tmp/merged-zero"
check "merge says /dev/zero is not JSON" grep -q "/dev/zero: not JSON" "$tmp/out"
expect_exit 2 "merge with a shard missing" "$bin" merge "$tmp/parts/partial-1-of-3.json" --out "$tmp/merged2"
check "merge says a shard is missing" grep -q "a shard is missing" "$tmp/out"
expect_exit 2 "merge refuses to overwrite" "$bin" merge "$tmp/parts/partial-1-of-3.json" "$tmp/parts/partial-2-of-3.json" "$tmp/parts/partial-3-of-3.json" --out "$tmp/merged"
check "merge names the existing file" grep -q "holds an earlier run (montecarlo.json" "$tmp/out"
expect_exit 0 "run --sample replays a sample" "$bin" run "$tmp/robust.toml" --sample 4 --seed 3 --no-series --quiet --out "$tmp/replay"
check "replayed metrics equal the sample's row" /usr/bin/python3 -c "
import csv, json, sys
s = json.load(open('$tmp/replay/summary.json'))['controllers']
rows = [r for r in csv.DictReader(open('$tmp/mc/samples.csv')) if r['sample'] == '4']
sys.exit(0 if len(rows) == 6 and all(float(r['max_abs_error_m']) == s[r['controller']]['max_abs_error_m'] and float(r['max_abs_u_cmd_V']) == s[r['controller']]['max_abs_u_cmd_V'] for r in rows) else 1)"
expect_exit 2 "montecarlo without [uncertainty]" "$bin" montecarlo "$src/scenarios/consistent-case1.toml" --out "$tmp/mc-none"
check "montecarlo says what is missing" grep -q "no \[uncertainty\] table" "$tmp/out"
expect_exit 2 "montecarlo with a bad shard" "$bin" montecarlo "$tmp/robust.toml" --shard 4/3 --out "$tmp/mc-bad"
check "bad shard message" grep -q "expected I/N with 1 <= I <= N" "$tmp/out"
expect_exit 2 "run --seed without --sample" "$bin" run "$tmp/robust.toml" --seed 3 --out "$tmp/r-bad"

# hyservo tune: a short PID search writes a tuned scenario that runs.
sed 's/^horizon_s = 20.0  *# "0-20 s"/horizon_s = 3.0 # shortened/' "$src/scenarios/consistent-case1.toml" >"$tmp/short.toml"
expect_exit 0 "tune pid" "$bin" tune "$tmp/short.toml" --controller pid --max-evals 30 --out "$tmp/tune"
check "tune prints the before/after table" grep -q "^objective mm" "$tmp/out"
check "tune writes tune.json" grep -q '"found_feasible": true' "$tmp/tune/tune.json"
check "tune writes the table to tune.txt" grep -q "^objective mm" "$tmp/tune/tune.txt"
expect_exit 0 "the tuned scenario runs" "$bin" run "$tmp/tune/consistent-case1-tuned.toml" --controller pid --no-series --quiet --out "$tmp/tuned-run"
expect_exit 2 "tune an undefined controller" "$bin" tune "$src/scenarios/paper-case1.toml" --controller pid --out "$tmp/tune-bad"
check "tune names the controller" grep -q "'pid' is not defined" "$tmp/out"

# An exported FMU carries the core library alone: its binaries load the C++ runtime and nothing
# else (no NLopt, matio with HDF5, libzip with curl, Kerberos, LDAP or toml++), all from inside it.
for kind in "--controller srise" "--plant"; do
  # shellcheck disable=SC2086
  expect_exit 0 "export-fmu $kind" "$bin" export-fmu "$src/scenarios/consistent-case1.toml" $kind \
    --out "$tmp/light"
done
core=libhyservo_core.so.$("$bin" --version | sed -E 's/^hyservo ([0-9]+)\.([0-9]+).*/\1.\2/')
for fmu in "$tmp"/light/*.fmu; do
  unpacked="${fmu%.fmu}"
  python3 -m zipfile -e "$fmu" "$unpacked"
  model="$unpacked/binaries/linux64/$(basename "$unpacked").so"
  # Every library either binary loads, by soname, with the process's own two left out (and the
  # sanitizers' runtimes, which an instrumented build adds to every binary).
  needs=$(env -u LD_LIBRARY_PATH ldd "$model" "$unpacked"/binaries/linux64/libhyservo_core.so.* |
    awk '/=>/ { print $1 }' | grep -v -E '^lib(asan|ubsan)\.so' | sort -u | tr '\n' ' ')
  echo "$(basename "$fmu") loads: $needs"
  check "$(basename "$fmu") loads only the core and the C++ runtime" \
    test "$needs" = "libc.so.6 libgcc_s.so.1 $core libm.so.6 libstdc++.so.6 "
  check "$(basename "$fmu") loads the core from inside the FMU" \
    grep -q "$core => $unpacked/binaries/linux64/" <(env -u LD_LIBRARY_PATH ldd "$model")
  check "$(basename "$fmu") resolves every library" bash -c "! env -u LD_LIBRARY_PATH ldd '$model' | grep -q 'not found'"
done

# hyservo benchmark: the short suite, kept when started again, bad input refused.
bsuite="$src/tests/data/benchmark-short.toml"
expect_exit 0 "benchmark of the short suite" "$bin" benchmark "$bsuite" --out "$tmp/bench" --quiet
check "benchmark: scorecard.md and .json" test -s "$tmp/bench/scorecard.md" -a -s "$tmp/bench/scorecard.json"
check "benchmark: a row per controller" test "$(grep -c '^| \(srise\|pid\) |' "$tmp/bench/scorecard.md")" -eq 2
expect_exit 0 "the first step by hand" "$bin" run "$src/scenarios/consistent-case1.toml" \
  --set simulation.horizon_s=1.0 --controller srise,pid --no-series --out "$tmp/bench-run" --quiet
check "benchmark: a run step's numbers are hyservo run's" python3 -c "
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a['controllers'] == b['controllers'] and a['parameters'] == b['parameters'], 'differ'
" "$tmp/bench/steps/case1/summary.json" "$tmp/bench-run/summary.json"
expect_exit 0 "benchmark again" "$bin" benchmark "$bsuite" --out "$tmp/bench" --quiet
check "benchmark again: every step kept" grep -q "(steps: 0 run, 4 kept)" "$tmp/out"
mkdir -p "$tmp/notbench" && echo a >"$tmp/notbench/mine.csv"
expect_exit 2 "benchmark into a folder of other files" "$bin" benchmark "$bsuite" --out "$tmp/notbench"
check "benchmark: says it is not a benchmark folder" grep -q "exists and is not a benchmark folder" "$tmp/out"
check "benchmark: the user's file untouched" test "$(cat "$tmp/notbench/mine.csv")" = a
expect_exit 2 "benchmark with another controller set on the same folder" "$bin" benchmark "$bsuite" \
  --controller rise --out "$tmp/bench"
check "benchmark: says the inputs changed" grep -q "was made from other inputs" "$tmp/out"
check "benchmark: the refused folder as it was" test "$(grep -c '^| ' "$tmp/bench/scorecard.md")" -eq 3
expect_exit 0 "benchmark --force with another controller set" "$bin" benchmark "$bsuite" \
  --controller rise --out "$tmp/bench" --force --quiet
check "benchmark --force: every step redone" grep -q "(steps: 4 run, 0 kept)" "$tmp/out"
check "benchmark --force: the new controller scored" grep -q "^| rise |" "$tmp/bench/scorecard.md"
expect_exit 2 "benchmark of an unknown controller" "$bin" benchmark "$bsuite" --controller srsie --out "$tmp/b2"
check "benchmark: names the controller" grep -q "srsie" "$tmp/out"
printf 'name = "x"\ncontrollers = ["pid"]\n[[step]]\nname = "a"\nkidn = "run"\n' >"$tmp/bad-suite.toml"
expect_exit 2 "benchmark of a suite with a typo" "$bin" benchmark "$tmp/bad-suite.toml" --out "$tmp/b3"
check "benchmark: did you mean" grep -q "bad-suite.toml:5:1: step\[0\].kidn: unknown key; did you mean 'kind'?" "$tmp/out"
check "benchmark: nothing written for bad input" test ! -e "$tmp/b2" -a ! -e "$tmp/b3"

# The registries: listings, and a controller from a plugin through run, batch and montecarlo.
expect_exit 0 "controllers --json" "$bin" controllers --json
check "controllers --json is a JSON array with srise's fields" python3 -c "
import json, sys
a = json.load(open('$tmp/out'))
s = [c for c in a if c['name'] == 'srise'][0]
assert [f['name'] for f in s['fields']] == ['k1', 'k2', 'k3', 'kr1', 'kr2', 'beta', 'gamma1']
assert s['fields'][6]['unit'] == 'V' and s['fields'][0]['required']"
expect_exit 0 "plants --json" "$bin" plants --json
check "plants lists linear and orifice with units" python3 -c "
import json
a = json.load(open('$tmp/out'))
assert [p['name'] for p in a][:2] == ['linear', 'orifice']
assert a[0]['fields'][0] == dict(a[0]['fields'][0], name='mass_kg', unit='kg')"
sed -e 's/^model = "linear" /model = "orifise"/' "$src/scenarios/consistent-case1.toml" >"$tmp/model.toml"
expect_exit 2 "unknown plant model" "$bin" run "$tmp/model.toml" --out "$tmp/bad"
check "unknown plant model suggests one" grep -q "unknown plant model; did you mean 'orifice'" "$tmp/out"
# The readers on foreign files: one line naming the file, exit 2, no hang, bounded memory.
mkdir -p "$tmp/foreign/d"
echo '{"controllers": 5}' >"$tmp/foreign/a.json"
expect_exit 2 "table on a summary of the wrong shape" "$bin" table "$tmp/foreign/a.json"
check "names the file and what is wrong" grep -q "a.json: not a hyservo summary (cannot use at() with number)" "$tmp/out"
ln -s loop "$tmp/foreign/loop"
expect_exit 2 "table on a symbolic-link loop" "$bin" table "$tmp/foreign/loop"
check "says it cannot read it" grep -q "loop: cannot read (Too many levels of symbolic links)" "$tmp/out"
mkfifo "$tmp/foreign/d/x.csv"
printf 'time_s,z1_m\n0,1\n0.1,abc\n' >"$tmp/foreign/d/y.csv"
expect_exit 2 "stats with a FIFO and a bad number" timeout -s KILL 20 "$bin" stats "$tmp/foreign/d"
check "the FIFO is skipped, not opened" grep -q "x.csv: not a regular file, skipped" "$tmp/out"
check "the bad number is named with its line" grep -q "y.csv:3: z1_m = 'abc': not a number" "$tmp/out"
rm "$tmp/foreign/d/x.csv" "$tmp/foreign/d/y.csv"
# JSON nested 10^6 deep: copying it recursed (table: exit 139), Python's decoder recurses too.
python3 -c "print('[' * 1000000 + ']' * 1000000)" >"$tmp/foreign/d/summary.json"
expect_exit 2 "table on a summary nested 10^6 deep" "$bin" table "$tmp/foreign/d"
check "says how deep it may be" grep -q "summary.json: not a hyservo summary (nested deeper than 64 levels)" "$tmp/out"
expect_exit 2 "plot on it" "$bin" plot "$tmp/foreign/d"
check "one line naming it" grep -q "summary.json: not readable as JSON (nested deeper than Python's JSON reader goes)" "$tmp/out"
python3 -c "print('{\"format\": \"hyservo-montecarlo-partial-1\", \"runs\": ' + '[' * 1000000 + ']' * 1000000 + '}')" >"$tmp/foreign/deep.json"
expect_exit 2 "merge of a partial nested 10^6 deep" "$bin" merge "$tmp/foreign/deep.json" --out "$tmp/foreign/m"
check "says how deep it may be" grep -q "deep.json: nested deeper than 64 levels" "$tmp/out"
rm "$tmp/foreign/d/summary.json"
truncate -s 64M "$tmp/foreign/d/sparse.csv"
expect_exit 2 "stats on a sparse 64 MB file" timeout -s KILL 20 "$bin" stats "$tmp/foreign/d"
check "refused at its first line" grep -q "sparse.csv:1: a line longer than 1 MiB" "$tmp/out"
rm -rf "$tmp/foreign"

expect_exit 0 "freqresp of two controllers" "$bin" freqresp --controller pid,srise --per-decade 3 \
  --from-Hz 1 --to-Hz 100 --out "$tmp/fr"
check "freqresp prints measured and closed-form margins" grep -q "^pid  *linear" "$tmp/out"
check "freqresp says what the linearisation leaves out" grep -q "srise: the linear loop leaves out beta sign(z3)" "$tmp/out"
check "freqresp.json has both controllers' margins" python3 -c "
import json, sys
j = json.load(open('$tmp/fr/freqresp.json'))
m = j['controllers']['pid']
assert abs(m['measured']['phase_margin_deg'] - m['model']['phase_margin_deg']) < 0.5, m
assert j['controllers']['srise']['model']['left_out'] == 'beta sign(z3)'
"
check "freqresp.csv has 7 frequencies per controller" test "$(grep -c '^pid,' "$tmp/fr/freqresp.csv")" -eq 7
expect_exit 2 "freqresp above 0.45/T_s is refused" "$bin" freqresp --to-Hz 3000 --out "$tmp/fr2"
check "the refusal names the limit" grep -q "to_Hz = 3000: expected <= 0.45 / simulation.period_s = 2250 Hz" "$tmp/out"
check "nothing written by the refused freqresp" test ! -e "$tmp/fr2"
expect_exit 2 "freqresp of an unknown controller" "$bin" freqresp --controller nope --out "$tmp/fr3"
expect_exit 0 "excite --respond writes a log" "$bin" excite --signal prbs --amplitude-V 0.05 \
  --duration-s 5 --respond --out "$tmp/log.csv"
check "the log has the identify columns" grep -q "^time_s,u_V,x1_m,pL_Pa,f_N$" "$tmp/log.csv"
check "the log has 25001 rows" test "$(wc -l < "$tmp/log.csv")" -eq 25002
expect_exit 2 "excite does not replace a file" "$bin" excite --out "$tmp/log.csv"
check "the refusal says so" grep -q "log.csv: exists; hyservo excite does not replace a file" "$tmp/out"
expect_exit 2 "excite with an unknown signal" "$bin" excite --signal square --out "$tmp/sq.csv"
check "the refusal lists the signals" grep -q "\-\-signal = 'square': expected \"prbs\", \"multisine\" or \"chirp\"" "$tmp/out"
expect_exit 0 "excite a multisine, u only" "$bin" excite --signal multisine --from-Hz 2 --to-Hz 50 \
  --duration-s 1 --out "$tmp/ms.csv"
check "u only" grep -q "^time_s,u_V$" "$tmp/ms.csv"
expect_exit 2 "excite of 5e8 rows (once held in memory until killed)" "$bin" excite \
  --duration-s 100000 --out "$tmp/long.csv"
check "the refusal names the longest record" grep -q "is more than 2000000 rows (400 s)" "$tmp/out"
check "nothing written by the refused excite" test ! -e "$tmp/long.csv"
expect_exit 0 "excite a closed-loop experiment" "$bin" excite "$src/scenarios/single-rod-case1.toml" \
  --respond --closed-loop pid --duration-s 1 --out "$tmp/cl.csv"
check "its log has 5001 rows" test "$(wc -l < "$tmp/cl.csv")" -eq 5002
expect_exit 2 "a closed loop with an unknown controller" "$bin" excite --respond --closed-loop nope \
  --out "$tmp/cl2.csv"
check "the refusal names it" grep -q "closed-loop nope: .*nope" "$tmp/out"
expect_exit 0 "identify the log" "$bin" identify "$tmp/log.csv" --out "$tmp/id"
check "identify prints the [nominal] it found" grep -q "^\[nominal\]" "$tmp/out"
check "identify.json has theta within 0.1 % and the tests" python3 -c "
import json
j = json.load(open('$tmp/id/identify.json'))
oe = j['output_error']
assert abs(oe['theta2_V_s_per_m'] / 1.61893 - 1) < 1e-3, oe
assert j['nrmse_fit_percent'] > 99 and j['converged'], j
assert len(j['residual_autocorrelation']) == 26
"
check "identified.toml joins a scenario" sh -c "cat '$src/scenarios/consistent-case1.toml' '$tmp/id/identified.toml' > '$tmp/idd.toml' && '$bin' check '$tmp/idd.toml' > /dev/null"
expect_exit 0 "identify with the linear model's own fit" "$bin" identify "$tmp/log.csv" \
  --model linear --out "$tmp/idm"
check "the plant fit is in identify.json with --set lines" python3 -c "
import json
p = json.load(open('$tmp/idm/identify.json'))['plant_fit']
assert p['model'] == 'linear' and p['converged'], p
assert abs(p['parameters']['mass_kg']['value'] / 30 - 1) < 1e-3, p['parameters']
assert p['set'][0].startswith('plant.mass_kg=')
"
check "and commented in identified.toml" grep -q "^#   mass_kg = " "$tmp/idm/identified.toml"
expect_exit 2 "identify with an unknown model" "$bin" identify "$tmp/log.csv" --model nope --out "$tmp/idn"
check "the refusal lists the models" grep -q "unknown plant model (registered: \"linear\", \"orifice\"" "$tmp/out"
expect_exit 2 "identify a log without x1_m" "$bin" identify "$tmp/ms.csv" --out "$tmp/id2"
check "the refusal names the column" grep -q "ms.csv: no column x1_m" "$tmp/out"
check "nothing written by the refused identify" test ! -e "$tmp/id2"
expect_exit 2 "identify with a filter above 0.25/T" "$bin" identify "$tmp/log.csv" \
  --filter-bandwidth-Hz 2000 --out "$tmp/id3"
check "the refusal names the limit" grep -q "filter_bandwidth_Hz = 2000 is above 0.25 / T = 1250 Hz" "$tmp/out"

if [ -n "${HYSERVO_EXAMPLE_PLUGIN:-}" ]; then
  ex="$src/examples/custom-controller/example.toml"
  expect_exit 2 "a plugin's controller without --plugin" "$bin" run "$ex" --out "$tmp/ex0"
  check "message says how plugins come in" grep -q "unknown controller.*--plugin" "$tmp/out"
  expect_exit 0 "run with --plugin" "$bin" run "$ex" --plugin "$HYSERVO_EXAMPLE_PLUGIN" \
    --controller example_pd,srise --out "$tmp/ex" --quiet
  check "plugin run wrote its CSV with its internal" grep -q "example_pd_error_m" <(head -1 "$tmp/ex/example_pd.csv")
  check "plugin run in summary.json" grep -q '"example_pd"' "$tmp/ex/summary.json"
  expect_exit 0 "batch with --plugin" "$bin" batch "$ex" --plugin "$HYSERVO_EXAMPLE_PLUGIN" \
    --grid controllers.example_pd.kp=100,200 --grid simulation.horizon_s=2.0 --out "$tmp/exb.csv"
  check "batch rows of the plugin controller" test "$(grep -c ',example_pd,true' "$tmp/exb.csv")" -eq 2
  expect_exit 0 "montecarlo with --plugin" "$bin" montecarlo "$ex" --plugin "$HYSERVO_EXAMPLE_PLUGIN" \
    --samples 4 --controller example_pd --out "$tmp/exmc"
  check "montecarlo of the plugin controller" grep -q '"example_pd"' "$tmp/exmc/montecarlo.json"
  expect_exit 0 "freqresp of a plugin controller" "$bin" freqresp "$ex" --plugin "$HYSERVO_EXAMPLE_PLUGIN" \
    --controller example_pd --per-decade 2 --to-Hz 100 --out "$tmp/exfr"
  check "a plugin written as a law gets the closed form too" python3 -c "
import json
c = json.load(open('$tmp/exfr/freqresp.json'))['controllers']['example_pd']
assert abs(c['measured']['phase_margin_deg'] - c['model']['phase_margin_deg']) < 0.01, c
"
  # The benchmark with a plugin's controller: in every step, tuned like the others, scored.
  expect_exit 0 "benchmark with a plugin's controller" "$bin" benchmark \
    "$src/tests/data/benchmark-short.toml" --plugin "$HYSERVO_EXAMPLE_PLUGIN" \
    --controller example_pd --out "$tmp/exbench"
  check "example_pd has a scorecard row" grep -q "^| example_pd | \[[0-9.e-]*\](steps/case1/) |" "$tmp/exbench/scorecard.md"
  check "example_pd ran in the first step" grep -q '"example_pd"' "$tmp/exbench/steps/case1/summary.json"
  check "example_pd was tuned" grep -q "kp = .*# tuned, was 150" "$tmp/exbench/steps/tune/tuned.toml"
  check "example_pd ran in the study" grep -q '"example_pd"' "$tmp/exbench/steps/robust/montecarlo.json"
  # An FMU's binary loads no plugin: exporting a plugin's controller is refused, nothing written
  # (it wrote an FMU that failed at fmi2Instantiate, exit 0).
  expect_exit 2 "export-fmu of a plugin's controller" "$bin" export-fmu "$ex" \
    --plugin "$HYSERVO_EXAMPLE_PLUGIN" --controller example_pd --out "$tmp/exfmu"
  check "the refusal names the plugin" grep -q "example_pd comes from the plugin .*libexample_pd_plugin.so; an FMU carries hyservo's own controllers only" "$tmp/out"
  check "no FMU written" test ! -e "$tmp/exfmu"
  expect_exit 0 "controllers lists the plugin's" "$bin" controllers --plugin "$HYSERVO_EXAMPLE_PLUGIN"
  check "with its gains" grep -q "kp .*V/m" "$tmp/out"
  expect_exit 2 "a plugin of another version is refused" "$bin" run "$ex" \
    --plugin "$HYSERVO_MISMATCHED_PLUGIN" --out "$tmp/ex9"
  check "refusal names both versions" grep -q "built against 'hyservo 0.0.1.*rebuild the plugin" "$tmp/out"
  check "nothing written by the refused run" test ! -e "$tmp/ex9"
fi


finish
