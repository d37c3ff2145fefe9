#!/bin/sh
# Build the OpenSubdiv reference tool (needs: apt-get install -y libosd-dev g++).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-"$here/build/osd_reference"}
mkdir -p "$(dirname "$out")"
g++ -std=c++17 -O2 -Wall -Wextra -o "$out" "$here/osd_reference.cpp" -losdCPU
echo "built $out"
