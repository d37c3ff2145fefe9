#!/bin/sh
# Build the OpenSubdiv tools (needs: apt-get install -y libosd-dev g++).
#   build.sh [OUT]            osd_reference (golden data)   -> build/osd_reference
#   build.sh --timing [OUT]   osd_timing (semisharp bench)  -> build/osd_timing
set -eu
here=$(cd "$(dirname "$0")" && pwd)
tool=osd_reference
if [ "${1:-}" = "--timing" ]; then
    tool=osd_timing
    shift
fi
out=${1:-"$here/build/$tool"}
mkdir -p "$(dirname "$out")"
g++ -std=c++17 -O2 -Wall -Wextra -o "$out" "$here/$tool.cpp" -losdCPU
echo "built $out"
