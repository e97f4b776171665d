#!/usr/bin/env bash
# The lcm-spy types jar holds a class for every .lcm type, and lcm-spy's own class
# discovery (lcm.util.ClassDiscoverer, what lcm.spy.Spy uses) finds each of them.
# Args: JAR LCMTYPES_DIR. Exit 77 (skipped) when no JDK built the jar.
set -euo pipefail
jar_file=$1
types_dir=$2
if [ ! -f "$jar_file" ]; then
  echo "SKIP: no types jar at $jar_file (no JDK when the project was configured)"
  exit 77
fi
found=$(CLASSPATH=$jar_file timeout 60 java -cp /usr/share/java/lcm.jar:"$jar_file" \
  lcm.util.ClassDiscoverer 2>/dev/null | awk -v j="$jar_file" '$1 == j && $2 == "class" {print $3}')
fail=0
count=0
for f in "$types_dir"/aurora_*_t.lcm; do
  name=$(basename "$f" .lcm)      # aurora_pose_t
  cls=aurora.${name#aurora_}      # aurora.pose_t
  count=$((count + 1))
  if ! grep -qx "$cls" <<<"$found"; then
    echo "FAIL: $cls (from $(basename "$f")) is not in $jar_file as lcm-spy sees it"
    fail=1
  fi
done
[ "$count" -gt 0 ] || { echo "FAIL: no .lcm files in $types_dir"; exit 1; }
expected=$(ls "$types_dir" | sed -n 's/^aurora_\(.*\)\.lcm$/aurora.\1/p')
for cls in $found; do
  grep -qx "$cls" <<<"$expected" || { echo "FAIL: $cls has no .lcm file"; fail=1; }
done
[ $fail = 0 ] && echo "ok: $count types, each a class lcm-spy discovers"
exit $fail
