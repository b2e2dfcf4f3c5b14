#!/usr/bin/env bash
# `make install` as a studio would use it: installed tools find their OCIO
# config, and a CMake project builds against find_package(hdrfilm).
#   tests/cli/test_install.sh BUILDDIR SOURCEDIR
set -eu
BUILD=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-install-XXXXXX)
trap 'rm -rf "$T"' EXIT
unset OCIO

cmake --install "$BUILD" --prefix "$T/prefix" > /dev/null
cd /   # nothing relative to the source or build tree
"$T/prefix/bin/hdrgamma" -v "$SRC/data/courtyard.exr" 2> "$T/log" | "$T/prefix/bin/hdrdither" -o "$T/x.png"
grep -q "colour config $T/prefix/bin/../share/hdrfilm/ocio/config.ocio" "$T/log"
test -s "$T/x.png"
test -f "$T/prefix/include/hdrfilm/display.h"
# The manual pages, found by man on the prefix's MANPATH, and the completion.
for page in hdrfilter.1 hdrbloom.1 hdrtonemap.1 hdrgamma.1 hdrdither.1 hdrfilm.7; do
    man -l "$T/prefix/share/man/man${page##*.}/$page" > /dev/null
done
[ "$(MANPATH="$T/prefix/share/man" man -w hdrtonemap)" = "$T/prefix/share/man/man1/hdrtonemap.1" ]
MANPATH="$T/prefix/share/man" man 7 hdrfilm 2>/dev/null | grep -q "THE SAMPLE STREAM"
reply=$(PATH="$T/prefix/bin:$PATH" bash -c '
    . "$0"
    fn=$(complete -p hdrtonemap | sed "s/.*-F \([^ ]*\).*/\1/")
    COMP_WORDS=(hdrtonemap --op rein); COMP_CWORD=2; "$fn"; echo "${COMPREPLY[*]}"' \
    "$T/prefix/share/bash-completion/completions/hdrtonemap")
echo "completion: hdrtonemap --op rein -> $reply"
[ "$reply" = "reinhard02 reinhard02-local" ]

mkdir "$T/consumer"
cat > "$T/consumer/CMakeLists.txt" <<'CM'
cmake_minimum_required(VERSION 3.18)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(hdrfilm REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hdrfilm::hdrfilm)
target_compile_definitions(consumer PRIVATE CONFIG="${hdrfilm_OCIO_CONFIG}")
CM
cat > "$T/consumer/main.cpp" <<'CPP'
#include <hdrfilm/color.h>
#include <cstdio>
int main() {
    hdrfilm::ColorConfig cfg;
    std::string err;
    float w[3];
    if (!cfg.load(CONFIG, err) || !cfg.luminance_weights("lin_rec709", w, err)) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return 1;
    }
    std::printf("%.6f %.6f %.6f\n", w[0], w[1], w[2]);
    return 0;
}
CPP
cmake -S "$T/consumer" -B "$T/consumer/build" -DCMAKE_PREFIX_PATH="$T/prefix" > "$T/cmake.log" 2>&1 \
    || { cat "$T/cmake.log"; exit 1; }
cmake --build "$T/consumer/build" > "$T/build.log" 2>&1 || { cat "$T/build.log"; exit 1; }
out=$("$T/consumer/build/consumer")
echo "consumer: $out"
[ "$out" = "0.212671 0.715160 0.072169" ]
echo "install: 1 passed, 0 failed"
