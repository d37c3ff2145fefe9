#!/bin/sh
# Build the OpenSubdiv tools (needs: apt-get install -y libosd-dev g++).
#   build.sh [OUT]            osd_reference (golden data)   -> build/osd_reference
#   build.sh --timing [OUT]   osd_timing (semisharp bench)  -> build/osd_timing
# osd_timing also times OpenSubdiv's GL compute evaluator (libosdGPU, in a headless EGL context)
# where libosdGPU, EGL's headers and a GL library are found (libegl-dev, libopengl-dev or
# libgl-dev); else it is built without it and says so in its output (gl_eval_ms null).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
tool=osd_reference
if [ "${1:-}" = "--timing" ]; then
    tool=osd_timing
    shift
fi
out=${1:-"$here/build/$tool"}
mkdir -p "$(dirname "$out")"
if [ "$tool" = osd_reference ]; then
    g++ -std=c++17 -O2 -Wall -Wextra -o "$out" "$here/$tool.cpp" -losdCPU
else
    gl=""
    for lib in OpenGL GL; do
        if printf 'int main(){return 0;}\n' | g++ -x c++ - -o /dev/null -losdGPU -lEGL -l$lib 2>/dev/null \
                && [ -f /usr/include/EGL/egl.h ] && [ -f /usr/include/opensubdiv/osd/glComputeEvaluator.h ]; then
            gl="-losdGPU -lEGL -l$lib"
            break
        fi
    done
    if [ -n "$gl" ]; then
        # shellcheck disable=SC2086
        g++ -std=c++17 -O2 -Wall -Wextra -o "$out" "$here/$tool.cpp" $gl -losdCPU
    else
        echo "build.sh: libosdGPU / EGL / GL not found: osd_timing built without OpenSubdiv's GL evaluator" >&2
        g++ -std=c++17 -O2 -Wall -Wextra -DOSD_TIMING_NO_GL -o "$out" "$here/$tool.cpp" -losdCPU
    fi
fi
echo "built $out"
