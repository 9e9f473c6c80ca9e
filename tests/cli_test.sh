#!/usr/bin/env bash
# End-to-end test of the hyservo command: exit codes, files written, messages.
#   cli_test.sh PATH/TO/hyservo SOURCE_DIR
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

expect_exit 0 "--version" "$bin" --version
check "--version prints the version" grep -q "^hyservo [0-9]" "$tmp/out"
expect_exit 0 "--help" "$bin" --help
check "--help lists run" grep -q "run" "$tmp/out"
# Help and suggestions as git and cargo give them (bare hyservo and a typo said "A subcommand is
# required" with no list; an unknown option "was not expected"; --set plant.mass no suggestion).
expect_exit 2 "bare hyservo (no command given)" "$bin"
check "bare hyservo lists the commands" grep -q "^  run  *Run a scenario" "$tmp/out"
expect_exit 0 "hyservo help" "$bin" help
check "hyservo help lists the commands" grep -q "^  montecarlo  *Monte Carlo" "$tmp/out"
expect_exit 0 "hyservo help run" "$bin" help run
check "hyservo help run is run's help" grep -q "^Usage: hyservo run \[OPTIONS\]" "$tmp/out"
expect_exit 2 "hyservo rnu" "$bin" rnu
check "a mistyped command gets the nearest" grep -q "^hyservo: no command 'rnu'; did you mean 'run'?" "$tmp/out"
expect_exit 2 "hyservo help rnu" "$bin" help rnu
check "help of a mistyped command gets the nearest" grep -q "no command 'rnu'; did you mean 'run'?" "$tmp/out"
expect_exit 0 "help run" "$bin" help run
check "run's help ends with examples" grep -q "^  hyservo run scenarios/consistent-case1.toml --controller srise,rise" "$tmp/out"
"$bin" completion bash > "$tmp/completion.bash"
check "the bash completion loads" bash -c "source '$tmp/completion.bash' && complete -p hyservo | grep -q _hyservo"
check "it completes a command" bash -c "source '$tmp/completion.bash'; COMP_WORDS=(hyservo ident); COMP_CWORD=1; _hyservo; [ \"\${COMPREPLY[*]}\" = identify ]"
check "it completes a command's option" bash -c "source '$tmp/completion.bash'; COMP_WORDS=(hyservo run --contr); COMP_CWORD=2; _hyservo; [ \"\${COMPREPLY[*]}\" = --controller ]"
check "zsh gets the same through bashcompinit" sh -c "'$bin' completion zsh | head -1 | grep -q '^#compdef hyservo'"
expect_exit 2 "completion of an unknown shell" "$bin" completion fish
"$bin" manpage > "$tmp/hyservo.1"
check "man -l renders the page without warnings" sh -c "test -z \"\$(man --warnings -l '$tmp/hyservo.1' 2>&1 > /dev/null)\""
check "the man page lists every command" sh -c "MANWIDTH=100 man -l '$tmp/hyservo.1' 2>/dev/null | grep -q '^   hyservo identify'"
expect_exit 2 "run --controllers" "$bin" run --controllers srise --out "$tmp/typo"
check "a mistyped option gets the nearest" grep -q "^hyservo run: no option '--controllers'; did you mean '--controller'?" "$tmp/out"
expect_exit 2 "montecarlo --sampels=3" "$bin" montecarlo --sampels=3 --out "$tmp/typo"
check "a mistyped option=value gets the nearest" grep -q "no option '--sampels'; did you mean '--samples'?" "$tmp/out"
expect_exit 2 "run --set plant.mass=30" "$bin" run --set plant.mass=30 --out "$tmp/typo"
check "a key without its unit gets the key with it" grep -q "plant.mass: unknown key; did you mean 'mass_kg'?" "$tmp/out"
check "nothing written by the refused commands" test ! -e "$tmp/typo"
# Plausibility warnings (the issue's commands): each names key, value and reason; --strict refuses.
expect_exit 0 "run with a length in mm written as m" "$bin" run --set trajectory.amplitude_m=20 \
  --controller pid --no-series --out "$tmp/plaus1" --quiet
check "the length warning names key, value and reason" grep -q "^hyservo run: warning: trajectory.amplitude_m = 20 m: the reference reaches |x1d| = .* beyond a metre" "$tmp/out"
expect_exit 0 "run with a 0.2 s sample period" "$bin" run --set simulation.period_s=0.2 \
  --controller pid --no-series --out "$tmp/plaus2" --quiet
check "the sampling warning compares Nyquist with the fastest mode" grep -q "^hyservo run: warning: simulation.period_s = 0.2 s: the Nyquist frequency pi/T_s = 15.71 rad/s is below the plant's fastest mode 974.6 rad/s" "$tmp/out"
expect_exit 2 "run --strict with a 0.2 s sample period" "$bin" run --set simulation.period_s=0.2 \
  --controller pid --no-series --out "$tmp/plaus3" --quiet --strict
check "--strict says the warnings are refused" grep -q "^hyservo run: --strict: 1 plausibility warning(s) refused" "$tmp/out"
check "--strict writes nothing" test ! -e "$tmp/plaus3"
expect_exit 0 "check of the paper's Case 1" "$bin" check "$src/scenarios/paper-case1.toml" --no-identity
check "the paper's valve gain cannot follow the reference" grep -q "^hyservo check: warning: \[trajectory\] = 0.06168 m/s (its peak speed, t = 20 s): faster than the valve can follow at u_sat: u_sat / theta2 = 1.004e-05 m/s" "$tmp/out"
expect_exit 2 "batch --strict with a low supply pressure in one variant" "$bin" batch \
  --grid plant.supply_pressure_Pa=21e6,1e6 --controller pid --out "$tmp/plaus4.csv" --strict
check "the batch names the variant" grep -q "^hyservo batch: error: variant 1: \[\[disturbance\]\] = 1000 N (its peak, t = 10.5 s): beyond the stall force A (P_s - P_r) = 900 N" "$tmp/out"
check "a clean scenario gives no warning" sh -c "'$bin' check --no-identity 2>&1 >/dev/null | grep -c warning | grep -q '^0$'"

expect_exit 0 "run --help" "$bin" run --help
check "run --help names --controller" grep -q -- "--controller" "$tmp/out"
expect_exit 0 "table --help" "$bin" table --help
expect_exit 2 "no subcommand" "$bin"
expect_exit 2 "unknown option" "$bin" run --bogus

# The built-in default (consistent Case 1) writes a CSV per controller, a summary and a table.
expect_exit 0 "run with no scenario" "$bin" run --out "$tmp/default"
check "table printed" grep -q "consistent-case1 .*srise" "$tmp/out"
for f in srise.csv rise.csv summary.json; do
  check "default run wrote $f" test -s "$tmp/default/$f"
done
check "a reproduction of the paper gets its claims judged" grep -q "^claim 3 " "$tmp/out"
# A scenario that does not declare reproduces_paper = true gets metrics only: no claims.
grep -v "^reproduces_paper" "$src/scenarios/consistent-case1.toml" | sed 's/^horizon_s = 20.0  *# "0-20 s"/horizon_s = 2.0 # shortened/' >"$tmp/own.toml"
expect_exit 0 "run of a user's own scenario" "$bin" run "$tmp/own.toml" --controller pid --no-series --out "$tmp/own"
check "no claims printed for it" sh -c "! grep -q '^claim ' '$tmp/out'"
check "no claims in its summary.json" grep -q '"claims": \[\]' "$tmp/own/summary.json"
# run --set: a value changed before validation, recorded in summary.json; bad ones refused.
expect_exit 0 "run --set" "$bin" run --controller pid --no-series --quiet --out "$tmp/set" --set simulation.horizon_s=1 --set simulation.initial.position_m=0.002
check "summary.json lists the overrides" grep -q '"simulation.initial.position_m=0.002"' "$tmp/set/summary.json"
check "the override took effect (max |z1| = the 2 mm start)" grep -q '"max_abs_error_m": 0.002,' "$tmp/set/summary.json"
expect_exit 2 "run --set out of range" "$bin" run --out "$tmp/set2" --set plant.mass_kg=-1
check "--set out of range: key, value, range" grep -q "plant.mass_kg = -1: out of range, expected > 0 kg" "$tmp/out"
expect_exit 2 "run --set without =" "$bin" run --out "$tmp/set2" --set plant.mass_kg
check "--set without =: says what it expects" grep -q "expected KEY=VALUE" "$tmp/out"
check "nothing written for a refused --set" test ! -e "$tmp/set2"
check "CSV header" grep -q "^time_s,x1d_m,x1_m,x2_m_per_s,x3_m_per_s2,z1_m,u_cmd_V,u_V,f_N,pL_Pa,tanh_zf,tanh_v$" "$tmp/default/srise.csv"
check "RISE CSV has its integral" grep -q "rise_integral_V$" "$tmp/default/rise.csv"
check "the default CSV keeps every 5th period: 20 001 rows" test "$(wc -l <"$tmp/default/srise.csv")" -eq 20002
check "summary.json says how the series was recorded" python3 -c "
import json, sys
s = json.load(open(sys.argv[1]))['series']
assert s['every'] == 5 and abs(s['interval_s'] - 1e-3) < 1e-15 and s['chosen'].startswith('default'), s
" "$tmp/default/summary.json"
expect_exit 0 "run --every 1" "$bin" run --controller srise --every 1 --quiet --out "$tmp/full"
check "--every 1: every period" test "$(wc -l <"$tmp/full/srise.csv")" -eq 100002
check "--every 1: the default's rows are among its rows" sh -c "awk 'NR == 1 || (NR - 2) % 5 == 0' '$tmp/full/srise.csv' | cmp -s - '$tmp/default/srise.csv'"
for key in max_abs_error_m rms_error_m max_abs_error_final_m max_abs_error_disturbance_m \
  max_abs_u_cmd_V saturated_fraction first_saturation_s theta_nominal; do
  check "summary has $key" grep -q "\"$key\"" "$tmp/default/summary.json"
done

# Every shipped scenario runs; --controller picks; --every decimates.
for s in paper-case1 paper-case2 consistent-case1 consistent-case2 consistent-case1-orifice; do
  expect_exit 0 "run $s" "$bin" run "$src/scenarios/$s.toml" --out "$tmp/$s" --quiet
  check "$s summary" test -s "$tmp/$s/summary.json"
done
expect_exit 0 "run paper-case1 srise only" "$bin" run "$src/scenarios/paper-case1.toml" --controller srise --every 100 --out "$tmp/only"
check "bound warning on the printed case" grep -q "the bound (13) fails: u_bar = 492" "$tmp/out"
check "only srise written" test ! -e "$tmp/only/rise.csv"
check "decimated CSV" test "$(wc -l <"$tmp/only/srise.csv")" -eq 1002
expect_exit 0 "table of finished runs" "$bin" table "$tmp/paper-case1" "$tmp/consistent-case2/summary.json"
check "table lists both" grep -q "consistent-case2" "$tmp/out"

expect_exit 0 "stats over a window" "$bin" stats "$tmp/default" --from 10 --to 12.5
check "stats names both runs" grep -q "^srise .*max|z1_m| over \[10, 12.5) s = " "$tmp/out"
expect_exit 2 "stats of a missing column" "$bin" stats "$tmp/default" --signal nope
check "stats names the column" grep -q "no column 'nope'" "$tmp/out"

# hyservo check: the paper's conditions, text and JSON, on every shipped scenario.
for s in paper-case1 paper-case2 consistent-case1 consistent-case2; do
  expect_exit 0 "check $s" "$bin" check "$src/scenarios/$s.toml" --no-identity
  check "check $s reports Lambda" grep -q "eig(Lambda (20))" "$tmp/out"
done
expect_exit 0 "check --json" "$bin" check "$src/scenarios/consistent-case1.toml" --json
check "check JSON has lambda_min" grep -q '"lambda_min"' "$tmp/out"
check "check JSON has the identity" grep -q '"lyapunov_identity_22"' "$tmp/out"
check "check: (13) holds for consistent Case 1" grep -q '"holds": true' "$tmp/out"
check "check: the identity converges where it applies" /usr/bin/python3 -c "
import json, sys; d = json.load(open('$tmp/out'))['lyapunov_identity_22']
sys.exit(0 if d['applicable'] and d['converges'] is True else 1)"
# (its plausibility warning goes to stderr, the JSON to stdout)
expect_exit 0 "check --json of the printed Case 1" sh -c "'$bin' check '$src/scenarios/paper-case1.toml' --json 2>/dev/null"
check "check: no convergence verdict where the identity does not apply" /usr/bin/python3 -c "
import json, sys; d = json.load(open('$tmp/out'))['lyapunov_identity_22']
sys.exit(0 if not d['applicable'] and d['converges'] is None else 1)"
expect_exit 2 "check of a bad scenario" "$bin" check "$tmp/nope.toml"

expect_exit 0 "run --no-series" "$bin" run --no-series --out "$tmp/noseries"
check "no CSV with --no-series" test ! -e "$tmp/noseries/srise.csv"
check "summary with --no-series" grep -q '"max_abs_error_m"' "$tmp/noseries/summary.json"

# A folder holding an earlier run: refused (nothing touched), or replaced as a whole with --force.
cp "$tmp/default/summary.json" "$tmp/summary.before"
expect_exit 2 "run into a folder with an earlier run" "$bin" run --out "$tmp/default" --every 1000
check "refusal says why" grep -q "holds an earlier run .*--force" "$tmp/out"
check "earlier run untouched" cmp -s "$tmp/default/summary.json" "$tmp/summary.before"
check "earlier CSV untouched" test "$(wc -l <"$tmp/default/srise.csv")" -eq 20002
mkdir -p "$tmp/default/figures" && touch "$tmp/default/figures/old.png" "$tmp/default/notes.txt"
expect_exit 0 "run --force replaces it" "$bin" run --out "$tmp/default" --every 1000 --force
check "says it replaced" grep -q "replaced the earlier run" "$tmp/out"
check "new CSV" test "$(wc -l <"$tmp/default/srise.csv")" -eq 102
check "figures the run did not write kept" test -e "$tmp/default/figures/old.png"
check "unrelated files kept" test -e "$tmp/default/notes.txt"
check "no temporary files left" test -z "$(ls -A "$tmp/default" | grep -E '\.tmp[0-9]+$|staging')"

# hyservo batch: a grid, bitwise the same whatever the thread count.
expect_exit 0 "batch, 1 thread" "$bin" batch --grid plant.mass_kg=25,35 --grid simulation.horizon_s=11.0 --controller srise,rise --threads 1 --out "$tmp/b1.csv"
check "batch says how many runs" grep -q "2 variants x 2 controllers = 4 runs" "$tmp/out"
expect_exit 0 "batch, 2 threads" "$bin" batch --grid plant.mass_kg=25,35 --grid simulation.horizon_s=11.0 --controller srise,rise --threads 2 --out "$tmp/b2.csv"
check "batch CSV identical across thread counts" cmp -s "$tmp/b1.csv" "$tmp/b2.csv"
check "batch CSV header" grep -q "^variant,plant.mass_kg,simulation.horizon_s,controller,completed,max_abs_error_m" "$tmp/b1.csv"
check "batch CSV rows" test "$(wc -l <"$tmp/b1.csv")" -eq 5
expect_exit 2 "batch with a bad grid value" "$bin" batch --grid plant.mass_kg=-3 --out "$tmp/b3.csv"
check "batch names the variant and key" grep -q "variant 0: .*plant.mass_kg = -3: out of range" "$tmp/out"
expect_exit 2 "batch with a malformed grid" "$bin" batch --grid plant.mass_kg --out "$tmp/b3.csv"

cp "$tmp/b1.csv" "$tmp/b1.keep"
expect_exit 2 "batch --out onto an existing file" "$bin" batch --grid plant.mass_kg=25 --grid simulation.horizon_s=1.0 --out "$tmp/b1.csv"
check "batch refuses to replace it without --force" grep -q "holds an earlier run (b1.csv).*--force" "$tmp/out"
check "the existing batch file is untouched" cmp -s "$tmp/b1.csv" "$tmp/b1.keep"
expect_exit 0 "batch --out --force replaces it" "$bin" batch --grid plant.mass_kg=25 --grid simulation.horizon_s=1.0 --controller pid --out "$tmp/b1.csv" --force
expect_exit 2 "batch with a key given twice" "$bin" batch --grid plant.mass_kg=25 --grid plant.mass_kg=35 --out "$tmp/b4.csv"
check "batch says the key is given twice" grep -q "'plant.mass_kg' is given twice" "$tmp/out"
expect_exit 2 "batch with a grid too large" "$bin" batch --grid plant.mass_kg=1:2:10000 --grid plant.area_m2=1e-4:1e-3:10000 --out "$tmp/b4.csv"
check "batch names the grid limit" grep -q "more than 1000000 combinations" "$tmp/out"

# An extreme bulk modulus: refused when read, naming it (was bad_alloc, or "flow_gain = inf").
expect_exit 2 "run with bulk_modulus_Pa = 1e30" "$bin" run --set plant.bulk_modulus_Pa=1e30 --controller pid --no-series --out "$tmp/stiff"
check "the stiffness message names bulk_modulus_Pa" grep -q "more than 1e9 RK4 substeps.*bulk_modulus_Pa = 1e+30" "$tmp/out"
check "and not the flow gain" sh -c "! grep -q 'flow_gain_m3_per_s_V = inf' '$tmp/out'"

# Small holes: negative seeds and samples, empty windows, folders and endless files as input.
expect_exit 2 "run --sample -1" "$bin" run "$src/scenarios/robust-case1.toml" --sample -1 --out "$tmp/neg"
expect_exit 2 "montecarlo --seed -1" "$bin" montecarlo "$src/scenarios/robust-case1.toml" --samples 2 --seed -1 --out "$tmp/neg"
check "nothing written for a negative seed" test ! -e "$tmp/neg"
expect_exit 2 "stats with an empty window" "$bin" stats "$tmp/default" --from 5 --to 5
check "stats says the window is empty" grep -q "an empty window" "$tmp/out"
expect_exit 2 "run of a folder" "$bin" run "$src/scenarios" --out "$tmp/dir"
check "a folder is named as such" grep -q "is a folder, not a scenario file" "$tmp/out"
expect_exit 2 "run of /dev/zero" "$bin" run /dev/zero --out "$tmp/zero"
check "an endless file is refused by size" grep -q "larger than 16 MiB" "$tmp/out"
expect_exit 2 "batch of /dev/zero" "$bin" batch /dev/zero --out "$tmp/zero.csv"
check "batch refuses it too" grep -q "larger than 16 MiB" "$tmp/out"
printf 'not json' >"$tmp/notjson.json"
expect_exit 2 "table of a file that is not JSON" "$bin" table "$tmp/notjson.json"
check "table says so without a raw library message" sh -c "grep -q 'not JSON at byte' '$tmp/out' && ! grep -q 'json.exception' '$tmp/out'"
sed 's/^name = "consistent-case1"/name = "..\/..\/escape"/' "$src/scenarios/consistent-case1.toml" >"$tmp/escape.toml"
expect_exit 2 "a scenario name that is a path" "$bin" run "$tmp/escape.toml" --out "$tmp/esc"
check "the name is refused as not a plain file name" grep -q "plain file-name component" "$tmp/out"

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

# Bad input: exit 2 and a message that names the problem.
sed 's/^mass_kg = 30.0/mass_kgs = 30.0/' "$src/scenarios/consistent-case1.toml" >"$tmp/bad-key.toml"
expect_exit 2 "unknown key" "$bin" run "$tmp/bad-key.toml" --out "$tmp/bad"
check "message names file, line, key" grep -q "bad-key.toml:14:1: plant.mass_kgs: unknown key; did you mean 'mass_kg'" "$tmp/out"
sed 's/^u_sat_V = 0.8  *# saturation limit/u_sat_V = -1 # saturation limit/' "$src/scenarios/consistent-case1.toml" >"$tmp/bad-range.toml"
expect_exit 2 "out of range" "$bin" run "$tmp/bad-range.toml" --out "$tmp/bad"
check "message names key, value, range" grep -q "simulation.u_sat_V = -1: out of range, expected > 0 V" "$tmp/out"
expect_exit 2 "missing file" "$bin" run "$tmp/nope.toml"
check "message names the file" grep -q "nope.toml: cannot open" "$tmp/out"
expect_exit 2 "unknown controller" "$bin" run --controller lqr --out "$tmp/bad"
check "message names the controller" grep -q "lqr" "$tmp/out"
check "nothing written for bad input" test ! -e "$tmp/bad/summary.json"

# A run that fails (orifice plant leaves its pressure envelope): exit 1, files still written,
# the summary says what stopped it.
sed -e 's/^model = "linear" /model = "orifice"/' -e 's/^leakage_m5_per_N_s = 9e-12 .*/&\nsupply_pressure_Pa = 1.0e6/' \
  "$src/scenarios/consistent-case1.toml" >"$tmp/fails.toml"
expect_exit 1 "failing run" "$bin" run "$tmp/fails.toml" --out "$tmp/fails" --quiet
check "failure reported" grep -q "Assumption 1" "$tmp/out"
check "summary written for failed run" grep -q '"completed": false' "$tmp/fails/summary.json"
check "CSV written for failed run" test -s "$tmp/fails/srise.csv"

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

echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
