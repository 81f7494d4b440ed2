#!/usr/bin/env bash
# All checks of dycurv, as CI runs them: set-up (as in scripts/run-main.sh), then
#   cargo fmt --all --check
#   cargo clippy --workspace --all-targets -- -D warnings
#   cargo test --workspace          (the test profile is optimised)
#   scripts/slurm-test.sh           (a single-node Slurm cluster runs a planned batch; as root)
# Stops at the first failure with a non-zero exit code and its full output. On success it
# prints only the test runner's summary lines.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/common.sh
. scripts/common.sh

ensure_system_packages
ensure_rust lint

log="$(mktemp)"
tests_log="$(mktemp)"
trap 'rm -f "$log" "$tests_log"' EXIT

step() {
    local name="$1"
    shift
    if ! "$@" >"$log" 2>&1 </dev/null; then
        cat "$log"
        echo "FAILED: $name ($*)" >&2
        exit 1
    fi
}

step "formatting" cargo fmt --all --check
step "clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
step "tests" cargo test --workspace --quiet
cp "$log" "$tests_log"
# the study examples of docs/validation.md run (with the test profile, whose build of the
# workspace `cargo test` has just made: no second, unoptimised build)
for example in report_comparison spiral_length_study curvature_study; do
    step "example $example" cargo run --quiet --profile test --example "$example"
done
# a real single-node Slurm cluster runs a planned batch (skipped, saying why, when not root)
step "slurm" bash scripts/slurm-test.sh
slurm_line="$(grep -E '^slurm test:' "$log" || true)"
cp "$tests_log" "$log"
[ -n "$slurm_line" ] && echo "$slurm_line"
# The runner's summary lines, then the totals as one plain line.
grep -E '^test result:' "$log" || true
awk '/^test result:/ {
        for (i = 1; i < NF; i++) {
            if ($(i + 1) ~ /^passed/) p += $i
            if ($(i + 1) ~ /^failed/) f += $i
        }
     }
     END { printf "tests: %d passed, %d failed\n", p, f }' "$log"
