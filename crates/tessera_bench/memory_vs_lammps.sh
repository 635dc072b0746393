#!/usr/bin/env bash
# Peak memory of Tessera and LAMMPS on the benchmark kit's workloads, one core:
# the maximum resident set size that GNU time reports for `tessera bench` and
# for the kit's LAMMPS driver on the same workload and N (a few steps: the
# peak is reached once the neighbour lists are built), and the bytes per
# particle of each.
#
#   bash crates/tessera_bench/memory_vs_lammps.sh          # N = 1e4, 1e5, 1e6
#   SIZES="100000" bash crates/tessera_bench/memory_vs_lammps.sh
#
# Environment as for vs_lammps.sh (PEERS, PEERS_CACHE, SIZES). Needs
# /usr/bin/time (Debian package `time`) and LAMMPS (`lammps`).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
peers="${PEERS:-$root/../shared/peers}"
export PEERS_CACHE="${PEERS_CACHE:-/tmp/peers_cache}"
sizes="${SIZES:-10000 100000 1000000}"
command -v lmp >/dev/null || { echo "LAMMPS not found: apt-get install lammps" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "/usr/bin/time not found: apt-get install time" >&2; exit 2; }
(cd "$root" && cargo build --release -q -p tessera_cli)
tessera="$root/target/release/tessera"
peak_kib() { /usr/bin/time -v "$@" 2>&1 >/dev/null | sed -n 's/.*Maximum resident set size (kbytes): //p'; }

echo "| workload | N | LAMMPS peak (MiB) | Tessera peak (MiB) | LAMMPS bytes/particle | Tessera bytes/particle | Tessera / LAMMPS |"
echo "|---|---|---|---|---|---|---|"
for w in hertz-short long-attraction; do
  for n in $sizes; do
    [ "$w" = long-attraction ] && [ "$n" -gt 100000 ] && continue
    # make the kit's input once, outside the measurement
    "$peers/run_lammps.sh" "$w" "$n" 1 1 >/dev/null 2>&1
    lammps=$(peak_kib "$peers/run_lammps.sh" "$w" "$n" 5 1)
    ours=$(peak_kib "$tessera" bench "$w" --n "$n" --steps 5 --threads 1)
    python3 -c "
l, t, n = $lammps, $ours, $n
print(f'| $w | {n} | {l / 1024:.1f} | {t / 1024:.1f} | {l * 1024 / n:.0f} | {t * 1024 / n:.0f} | {t / l:.2f} |')"
  done
done
