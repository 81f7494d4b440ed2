#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the files the project ships (models, scenarios, geometry
# specs, profiles, contact functions; the SIMPACK target gets the S1002 and UIC60 profiles
# written in SIMPACK's text format). The corpus is generated, not committed (.gitignore).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
root=..
mkdir -p corpus/{vehicle,scenario,geometry_spec,profile,simpack_profile,contact_functions}
cp "$root"/models/*.ron corpus/vehicle/
cp "$root"/models/scenarios/*.ron corpus/scenario/
cp "$root"/profiles/*.geometry.ron corpus/geometry_spec/
cp "$root"/profiles/*.profile corpus/profile/
cp "$root"/profiles/*.functions.ron corpus/contact_functions/
# SIMPACK text: type 1 wheel, 0 rail; y, z in mm as written by dycurv's own format
for p in s1002 uic60; do
    kind=0
    grep -q '^kind: wheel' "$root/profiles/$p.profile" && kind=1
    {
        printf '! %s\n header.begin\n  version = 1\n  type = %s\n header.end\n' "$p" "$kind"
        printf ' spline.begin\n  units.len.f = 1000.0\n  point.begin\n'
        awk 'f && NF == 2 { printf "%s\t%s\n", $1, $2 } /^points:/ { f = 1 }' \
            "$root/profiles/$p.profile"
        printf '  point.end\n spline.end\n'
    } >"corpus/simpack_profile/$p.prw"
done
echo "corpus seeded: $(find corpus -type f | wc -l) files"
