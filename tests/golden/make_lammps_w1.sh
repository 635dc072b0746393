#!/usr/bin/env bash
# Regenerates w1_n10000_steps200.txt: the benchmark kit's W1 (hertz-short,
# gran/hertz/history, velocity Verlet at dt = 0.005, fix viscous 1.0) for
# N = 10000, run 200 steps by serial LAMMPS, positions dumped by id with 17
# significant digits (LAMMPS wraps them into the periodic box).
#
#   bash tests/golden/make_lammps_w1.sh     # needs lmp (apt-get install lammps)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
peers="${PEERS:-$here/../../../shared/peers}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
python3 "$peers/gen_config.py" data 10000 config.data >&2
cat > in.golden <<DECK
include         $peers/decks/common_head.in
pair_style      gran/hertz/history 1000.0 0.0 0.0 0.0 0.0 0
pair_coeff      * *
run             200
write_dump      all custom positions.txt id x y modify sort id format float %.17g
DECK
OMP_NUM_THREADS=1 lmp -in in.golden -var data config.data -var steps 200 -var skin 0.1 \
  -var deckdir "$peers/decks" -log none -screen none -nocite
# id x y, one particle per line (the dump's 9 header lines dropped)
tail -n +10 positions.txt > "$here/w1_n10000_steps200.txt"
wc -l "$here/w1_n10000_steps200.txt" >&2
