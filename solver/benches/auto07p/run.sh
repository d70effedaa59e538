#!/bin/sh
# Runs AUTO-07p on the 9-state test system: the equilibrium branch up to its Hopf point
# (c.gear9.eq), then 100 periodic orbits with Floquet multipliers from it (c.gear9.po).
# usage: sh run.sh WORKDIR [NTST [cmp]]   — AUTO's files (fort.*) are written in WORKDIR;
# with `cmp`, also the run with user points at shimmy's μ (c.gear9.cmp), its fort.7 rows printed.
# The first call compiles gear9.exe in WORKDIR (needs gfortran and the auto-07p package).
set -e
here=$(cd "$(dirname "$0")" && pwd)
work=${1:?usage: sh run.sh WORKDIR [NTST]}
ntst=${2:-20}
AUTO_DIR=${AUTO_DIR:-/usr/lib/auto-07p}
mkdir -p "$work"
cd "$work"
if [ ! -x gear9.exe ] || [ "$here/gear9.f90" -nt gear9.exe ]; then
    gfortran -O2 -std=legacy -fopenmp -c "$here/gear9.f90" -o gear9.o
    gfortran -O2 -fopenmp gear9.o "$AUTO_DIR"/lib/*.o -o gear9.exe
fi
# One thread: AUTO's OpenMP threads only spin on a shared 2-core machine (4 s instead of 0.5 s).
export OMP_NUM_THREADS=1
./gear9.exe < "$here/c.gear9.eq" > eq.out
cp fort.8 fort.3
sed "s/NTST=  20/NTST=  $ntst/" "$here/c.gear9.po" > c.po
./gear9.exe < c.po > po.out
grep "Total Time" eq.out po.out
if [ "${3:-}" = cmp ]; then
    ./gear9.exe < "$here/c.gear9.cmp" > cmp.out
    awk '$3 == -4 || $3 == 4' fort.7   # TY ±4: a user point (UZ)
fi
