#!/usr/bin/env bash
# The two speed measurements of issue #22 (docs/performance.md, "Speed targets"), each run
# three times, printing every run's wall and CPU time and the median wall time:
#   1. the main job with every output (history.csv, summary.json, eight plot files),
#   2. a 1000-case --summary-only sweep: the conventional and the radial car with new AAR
#      wheels on the baseline curve entry, 10 primary longitudinal stiffnesses x 5 flange
#      frictions x 10 speeds.
# Builds dycurv in release mode first (quietly). Output folders go to a temporary folder,
# removed at the end. Needs GNU time (/usr/bin/time).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --quiet --bin dycurv
bin="${CARGO_TARGET_DIR:-target}/release/dycurv"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# runs "$@" three times; prints each run's times and the median wall time
measure() {
    local label="$1" walls=()
    shift
    for i in 1 2 3; do
        /usr/bin/time -o "$out/time" -f "%e %U %S" "$@" >/dev/null 2>"$out/stderr" || {
            cat "$out/stderr" >&2
            exit 1
        }
        read -r wall user sys <"$out/time"
        echo "$label run $i: ${wall} s wall, ${user} s user, ${sys} s system"
        walls+=("$wall")
    done
    printf '%s\n' "${walls[@]}" | sort -g | sed -n 2p | sed "s/^/$label median: /; s/$/ s wall/"
}

measure "main job" "$bin" run models/conventional-new-aar.ron \
    --scenario models/scenarios/curve-entry-10deg.ron --out "$out/main"
measure "1000-case sweep" "$bin" batch models/conventional-new-aar.ron models/radial-new-aar.ron \
    --vary truck.primary.kx=60000,80000,100000,120000,140000,160000,180000,200000,220000,240000 \
    --vary wheelset.contact.mu_flange=0.2,0.25,0.3,0.35,0.4 \
    --vary scenario.speed=36,38,40,42,44,46,48,50,52,54 \
    --summary-only --out "$out/sweep"
