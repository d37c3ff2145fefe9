#!/bin/sh
# Generate the golden files of one shape at one level, both crease methods.
#   usage: generate_one.sh TOOL SHAPE.obj LEVEL OUT_DIR [NAME]
# SCHEME=loop in the environment refines with OpenSubdiv's Loop scheme (default: catmark).
# Writes OUT_DIR/NAME.lLEVEL.uniform.txt.gz and OUT_DIR/NAME.lLEVEL.chaikin.txt.gz.  When the
# V and F sections of the chaikin data are identical to the uniform ones, the chaikin file
# keeps only its '#' header, a line "# data_same_as NAME.lLEVEL.uniform.txt.gz" and its own
# E section (edge sharpness can differ even where no vertex moves).
set -eu
tool=$1 obj=$2 level=$3 out=$4
name=${5:-$(basename "$obj" .obj)}
u="$out/$name.l$level.uniform.txt"
c="$out/$name.l$level.chaikin.txt"
"$tool" "$obj" "$level" uniform "$u" "$name" --scheme "${SCHEME:-catmark}"
"$tool" "$obj" "$level" chaikin "$c" "$name" --scheme "${SCHEME:-catmark}"
awk '/^E /{exit} !/^#/' "$u" >"$u.vf"
awk '/^E /{exit} !/^#/' "$c" >"$c.vf"
if cmp -s "$u.vf" "$c.vf"; then
  {
    grep '^#' "$c"
    echo "# data_same_as $name.l$level.uniform.txt.gz (V and F sections identical to the uniform crease method; E section below is this file's own)"
    awk 'f || /^E /{f=1; print}' "$c"
  } >"$c.alias"
  mv "$c.alias" "$c"
fi
rm -f "$u.vf" "$c.vf"
gzip -n -9 -f "$u" "$c"
