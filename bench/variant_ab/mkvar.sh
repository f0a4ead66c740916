#!/bin/bash
# Build one kernel variant as a shared object for the in-process A/B harness.
# usage: bench/variant_ab/mkvar.sh OUT.so STREAM_COLLIDE.cpp [-DNAME=VALUE ...]
#   STREAM_COLLIDE.cpp: a copy of kernels/stream_collide.cpp (edited, or from an
#   older commit: git show REV:kernels/stream_collide.cpp > /tmp/sc_rev.cpp); the
#   other kernels come from the working tree. Flags are the release preset's.
set -euo pipefail
out=$1; src=$2; shift 2
root=$(cd "$(dirname "$0")/../.." && pwd)
F="-I$root -I$root/kernels -O3 -DNDEBUG -fopenmp -march=native -mprefer-vector-width=512 -foffload=disable -fno-math-errno -std=c++20 -fPIC"
d=$(mktemp -d)
for k in "$root"/kernels/*.cpp; do  # every kernel but the one given
  b=$(basename "$k" .cpp)
  [ "$b" = stream_collide ] || g++ $F "$@" -c "$k" -o "$d/$b.o" &
done
g++ $F "$@" -c "$src" -o "$d/stream_collide.o"
g++ $F -c "$root/bench/variant_ab/wrap.cpp" -o "$d/wrap.o"
wait
g++ -shared -fopenmp -Wl,-Bsymbolic "$d"/*.o -o "$out"
rm -rf "$d"
