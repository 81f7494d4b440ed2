#!/usr/bin/env bash
# dycurv against the DYTSI peer on DYTSI's Cooperrider car: both programs on the same cases,
# one table (README, "Side by side with DYTSI").
#
#   benches/dytsi/compare.sh DYTSI_BINARY [OUT_DIR]
#
# DYTSI_BINARY: a DYTSI build (github.com/daniele-bigoni/dytsi, built as
# ../shared/reference/peers/dytsi/MODEL.md section 1 says; it is not part of this project).
# SWEEP=sample: DYTSI's straight sweep up at every tenth speed only (see below).
# OUT_DIR (default target/dytsi-comparison) receives dytsi/ (DYTSI's run folder, with its
# RSGEO table copied from ../shared), dycurv/ (dycurv's output folders), every case's CPU
# seconds (<case>.cpu, user + system, from /usr/bin/time) and the results: comparison.md,
# comparison.json, transient.csv and transient.png/svg, bifurcation.png/svg.
#
# Environment: SHARED (default ../shared beside the checkout), DYTSI_CORRECTED (a second DYTSI
# build with the corrections of benches/dytsi/README.md, for the like-with-like linear
# critical speed), REUSE=1 to keep DYTSI's outputs
# of an earlier run (DYTSI takes about an hour here: its transient alone about 11 minutes of
# CPU, its straight-track sweep about half an hour), MACHINE (the machine's name in the
# table; default from /proc/cpuinfo and nproc).
#
# The cases and how each is run are in dytsi_inputs.py (DYTSI) and below (dycurv); the rules
# that turn outputs into figures are in compare.py, applied to both programs alike.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
here="$root/benches/dytsi"
dytsi="${1:?usage: benches/dytsi/compare.sh DYTSI_BINARY [OUT_DIR]}"
out="${2:-$root/target/dytsi-comparison}"
shared="${SHARED:-$root/../shared}"
table="$shared/reference/peers/dytsi/RSGEO.dat"
[ -x "$dytsi" ] || { echo "compare.sh: $dytsi is not an executable DYTSI build" >&2; exit 2; }
[ -f "$table" ] || { echo "compare.sh: no DYTSI contact table at $table (set SHARED)" >&2; exit 2; }
command -v /usr/bin/time >/dev/null || { echo "compare.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
machine="${MACHINE:-$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'), $(nproc) cores}"
mkdir -p "$out/dytsi/RSGEO/1o40" "$out/dycurv"
out="$(cd "$out" && pwd)"
cp "$table" "$out/dytsi/RSGEO/1o40/RSGEO.dat"

# CPU seconds (user + system) of a command into FILE: timed FILE COMMAND...
timed() {
    local file="$1"
    shift
    /usr/bin/time -f "%U %S" -o "$file.raw" "$@"
    local rc=$?
    # the last line: /usr/bin/time puts "Command exited with non-zero status N" before it
    tail -n 1 "$file.raw" | awk '{print $1 + $2}' >"$file"
    rm -f "$file.raw"
    return $rc
}

echo "== building dycurv (test profile: optimised)"
(cd "$root" && cargo build --quiet --profile test --bin dycurv --example matrix_eigenvalues --example plot_csv)
bin="$root/target/debug/dycurv"
model="$root/models/cooperrider-dytsi-table.ron"

echo "== DYTSI ($dytsi)"
python3 "$here/dytsi_inputs.py" "$out/dytsi"
# SWEEP=sample runs every tenth speed of DYTSI's sweep up instead of all 141 (its speeds are
# independent runs; the table scales the CPU time by 141/15)
up_case=up
[ "${SWEEP:-full}" = sample ] && up_case=up-sample
for case in transient transient-ref linear curve down $up_case; do
    # (down-short is for the corrected build only)
    if [ "${REUSE:-0}" = 1 ] && [ -s "$out/dytsi/$case.cpu" ]; then
        echo "   $case: kept from an earlier run"
        continue
    fi
    echo "   $case ..."
    rm -rf "$out/dytsi/Output/$case" "$out/dytsi/Output/$case"-*
    # DYTSI asks whether to use an existing output folder; `yes` answers
    (cd "$out/dytsi" && timed "$case.cpu" sh -c "yes y | '$dytsi' -T -nt $case.xml > $case.log 2>&1") || {
        echo "compare.sh: DYTSI failed on $case (see $out/dytsi/$case.log)" >&2
        exit 1
    }
done

if [ -n "${DYTSI_CORRECTED:-}" ]; then
    # a DYTSI build with the three corrections of benches/dytsi/README.md: its linear
    # critical speed, curving loads, transient and limit cycles, like with like
    echo "== DYTSI corrected ($DYTSI_CORRECTED): linear, curve, transient, down to 115 m/s"
    mkdir -p "$out/dytsi-corrected/RSGEO/1o40"
    cp "$table" "$out/dytsi-corrected/RSGEO/1o40/RSGEO.dat"
    for case in linear curve transient-ref down-short; do
        cp "$out/dytsi/$case.xml" "$out/dytsi-corrected/"
        rm -rf "$out/dytsi-corrected/Output/$case" "$out/dytsi-corrected/Output/$case"-*
        (cd "$out/dytsi-corrected" && sh -c "yes y | '$DYTSI_CORRECTED' -T -nt $case.xml > $case.log 2>&1")
    done
fi

echo "== dycurv"
y="$out/dycurv"
scn="$root/models/scenarios"
# the transient at matched accuracy (rtol 1e-9: its error against its own rtol 1e-10 run, about
# 1 um, is below DYTSI's against DYTSI's tight BDF run, 3 um; compare.py prints both), and the
# reference (beyond the default limit of steps per simulated second: --allow-large)
timed "$y/transient.cpu" "$bin" run "$model" --scenario "$scn/dytsi-transient-40ms.ron" \
    --set scenario.rtol=1e-9 --out "$y/transient" >/dev/null
"$bin" run "$model" --scenario "$scn/dytsi-transient-40ms.ron" --set scenario.rtol=1e-10 \
    --allow-large --out "$y/transient-ref" >/dev/null
# the linear critical speed, 100 to 112 m/s every 0.5 m/s as DYTSI's Jacobians
speeds="$(python3 -c 'print(",".join("%g" % (100 + 0.5 * k) for k in range(25)) + "m/s")')"
"$bin" stability "$model" --speeds "$speeds" --out "$y/linear" >/dev/null
# the continuation down (130 to 20 m/s) and the straight-track sweep up (20 to 160 m/s), 10 s
# per 1 m/s step as DYTSI's; a branch that derails at some speed exits 3 and keeps the rest
timed "$y/nonlinear.cpu" "$bin" stability "$model" --speeds 20,130m/s --nonlinear \
    --speed-step 1m/s --branches down --out "$y/nonlinear" >/dev/null 2>"$y/nonlinear.log" || true
timed "$y/up.cpu" "$bin" stability "$model" --speeds 20,160m/s --nonlinear \
    --speed-step 1m/s --branches up --out "$y/up" >/dev/null 2>"$y/up.log" || true
# the 1600 m curve at four speeds, the entry spiral 20 s long at each
for v in 10 20 30 40; do
    "$bin" run "$model" --scenario "$scn/dytsi-curve-1600m.ron" --set "scenario.speed=$v" \
        --set "scenario.track.sections.1.length=$((v * 20))" --out "$y/curve-$v" >/dev/null
done

echo "== comparison"
(cd "$here" && python3 compare.py "$out/dytsi" "$y" "$out" "$machine")
"$root/target/debug/examples/plot_csv" \
    "Transient 40 m/s from offset wheelsets: trailing bogie's leading wheelset (TL, ws3)" \
    "time [s]" "lateral displacement [mm]" "$out/transient" \
    "$out/transient.csv:t:DYTSI ws3.y:DYTSI" "$out/transient.csv:t:dycurv ws3.y:dycurv"
cp "$y/nonlinear/bifurcation.png" "$out/bifurcation-down.png" 2>/dev/null || true
cp "$y/up/bifurcation.png" "$out/bifurcation-up.png" 2>/dev/null || true
echo "results in $out"
