#!/usr/bin/env bash
# End-to-end test of the hyservo command: help, run, check, batch and bad input (exit codes, files
# written, messages); the studies and the readers are in cli_studies_test.sh.
#   cli_test.sh PATH/TO/hyservo SOURCE_DIR
source "$(dirname "$0")/cli_lib.sh" "$@"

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
# An input that is a FIFO with no writer (or a pipe that never writes) is waited on, but a stop
# signal ends the wait: exit 143, naming the file (the first SIGTERM was ignored: blocked in open).
mkfifo "$tmp/fifo.toml"
"$bin" run "$tmp/fifo.toml" --out "$tmp/fifo-out" >"$tmp/fifo.out" 2>&1 &
waiter=$!
sleep 0.3
kill -TERM "$waiter"
wait "$waiter"
check "a FIFO input: SIGTERM ends the wait, exit 143" test $? -eq 143
check "a FIFO input: says so" grep -q "fifo.toml: interrupted while waiting for its contents" "$tmp/fifo.out"
(sleep 0.3; cat "$src/scenarios/consistent-case1.toml" >"$tmp/fifo.toml") &
expect_exit 0 "a FIFO input whose writer comes later is read" "$bin" check "$tmp/fifo.toml" --no-identity
expect_exit 0 "a pipe is read (process substitution)" bash -c \
  "'$bin' check <(cat '$src/scenarios/consistent-case1.toml') --no-identity"
# A scenario whose true plant is not (5)'s: refused as input, naming the command and the file.
expect_exit 2 "check of a plant the checks do not apply to" "$bin" check \
  "$src/scenarios/single-rod-case1.toml"
check "the refusal names the command and the file" \
  grep -q "^hyservo check: .*single-rod-case1.toml: the theory checks need" "$tmp/out"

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
# A user's own CSV of the name is never written over, not even with --force (it was).
printf 'my,data\n1,2\n' >"$tmp/mine.csv"
expect_exit 2 "batch --force onto a user's CSV" "$bin" batch --grid plant.mass_kg=25 \
  --grid simulation.horizon_s=1.0 --controller pid --out "$tmp/mine.csv" --force
check "the refusal says why" grep -q "mine.csv: exists and is not a table hyservo batch wrote" "$tmp/out"
check "the user's CSV is untouched" test "$(cat "$tmp/mine.csv")" = "$(printf 'my,data\n1,2')"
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

finish
