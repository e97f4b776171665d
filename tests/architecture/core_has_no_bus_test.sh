#!/usr/bin/env bash
# The core libraries cannot know the bus (cmake/AuroraCore.cmake); this shows that the build
# makes it so, and that no core source tries. Usage: core_has_no_bus_test.sh CXX SRC_DIR GEN_DIR
set -uo pipefail
cxx=$1 src=$2 gen=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if "$@"; then echo "ok: $desc"; else echo "FAILED: $desc"; fail=1; fi; }

printf '#include "common/bus/bus.h"\n' > "$tmp/bus.cc"
printf '#include "common/wire/pose_wire.h"\n' > "$tmp/wire.cc"
printf '#include "aurora/pose_t.hpp"\n' > "$tmp/lcmtype.cc"
flags=(-std=c++17 -fsyntax-only -I"$src" -I"$gen" -I/usr/include/eigen3)

desc="a core source that includes a bus header does not compile, and says why"
"$cxx" "${flags[@]}" -DAURORA_CORE_LIBRARY -I"$gen/lcm" "$tmp/bus.cc" 2> "$tmp/err1"
check grep -q "a core library (aurora_\*_core, no bus) includes a bus or wire header" "$tmp/err1"
desc="... nor one that includes the wire layer"
"$cxx" "${flags[@]}" -DAURORA_CORE_LIBRARY -I"$gen/lcm" "$tmp/wire.cc" 2> "$tmp/err2"
check grep -q "a core library" "$tmp/err2"
desc="the same header compiles in an adapter (so the refusal is the guard's)"
check "$cxx" "${flags[@]}" -I"$gen/lcm" "$tmp/bus.cc"
desc="the lcm-gen types are not on a core library's include path"
"$cxx" "${flags[@]}" -DAURORA_CORE_LIBRARY "$tmp/lcmtype.cc" 2> "$tmp/err3"
check grep -q "aurora/pose_t.hpp: No such file" "$tmp/err3"

desc="no core source names the bus, the wire layer, lcm-gen types or LCM"
core_dirs=("$src"/services/*/core "$src"/common/{config,geometry,mesh,sim,image,clock})
[ "${#core_dirs[@]}" -ge 11 ] || { echo "FAILED: expected 5 service cores and 6 common folders"; fail=1; }
hits=$(grep -rnE '#include *[<"](aurora/|common/bus/|common/wire/|lcm/)' "${core_dirs[@]}" || true)
if [ -n "$hits" ]; then echo "$hits"; fi
check test -z "$hits"
exit $fail
