#!/bin/sh
# Regenerate tests/data/osd-golden-loop/ from OpenSubdiv's Loop regression shapes.
#   usage: tools/osd_reference/generate_loop.sh ["SHAPES_DIR ..."] [OUT_DIR]
# Needs libosd-dev (OpenSubdiv 3.5.0 on Debian bookworm), g++, gzip.
# Writes NAME.lN.METHOD.txt.gz (Sdc::SCHEME_LOOP) for every */*.obj of the shape directories
# (default: OpenSubdiv's Loop shapes and our own, tests/data/loop-shapes), N = 1..3,
# METHOD = uniform, chaikin, except the levels that tools/osd_reference/skip_loop.txt leaves out.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
shapes=${1:-"$root/tests/data/opensubdiv-loop-shapes $root/tests/data/loop-shapes"}
out=${2:-"$root/tests/data/osd-golden-loop"}
tool="$here/build/osd_reference"
"$here/build.sh" "$tool" >/dev/null
mkdir -p "$out"
rm -f "$out"/*.txt.gz "$out"/*.txt "$out"/*.log
jobs=${JOBS:-$(nproc 2>/dev/null || echo 4)}
for obj in $(for dir in $shapes; do ls "$dir"/*.obj; done); do
  name=$(basename "$obj" .obj)
  # the highest level generated: the second word of the shape's line in skip_loop.txt, else 3
  top=$(awk -v n="$name" '$1 == n {print $2}' "$here/skip_loop.txt")
  for level in 1 2 3; do
    if [ -n "$top" ] && [ "$level" -gt "$top" ]; then continue; fi
    echo "$obj $level $name"
  done
done | SCHEME=loop xargs -P "$jobs" -L 1 sh -c '
  log="$3/$6.l$5.log"
  "$2" "$1" "$4" "$5" "$3" "$6" 2>"$log" || echo "FAILED: $6 level $5" >>"$log"
' sh "$tool" "$here/generate_one.sh" "$out"
status=0
for log in "$out"/*.log; do
  [ -e "$log" ] || continue
  if [ -s "$log" ]; then cat "$log" >&2; if grep -q '^FAILED' "$log"; then status=1; fi; fi
  rm -f "$log"
done
echo "wrote $(ls "$out"/*.txt.gz | wc -l) files, $(du -sh --apparent-size "$out" | cut -f1) in $out"
exit $status
