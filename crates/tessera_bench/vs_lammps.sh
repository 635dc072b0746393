#!/usr/bin/env bash
# Tessera against LAMMPS on the benchmark kit's workloads, side by side in one
# run on this machine: for each row, the kit's LAMMPS driver and `tessera bench`
# run the same workload, N, steps and core count, one after the other; the
# table gives both particle-step rates and their ratio. A second table gives
# the bundled tissue (`tessera bench epithelium`) beside W1 at its size.
#
#   bash crates/tessera_bench/vs_lammps.sh            # N = 1e4 and 1e5, 1 and 2 cores
#   SIZES="10000" bash crates/tessera_bench/vs_lammps.sh
#
# Environment: PEERS (the kit's folder, default ../shared/peers from the
# repository root), PEERS_CACHE (its work dir, default /tmp/peers_cache),
# SIZES (default "10000 100000"), THREADS (default "1 2").
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
peers="${PEERS:-$root/../shared/peers}"
export PEERS_CACHE="${PEERS_CACHE:-/tmp/peers_cache}"
sizes="${SIZES:-10000 100000}"
threads="${THREADS:-1 2}"
command -v lmp >/dev/null || { echo "LAMMPS not found: apt-get install lammps" >&2; exit 2; }
(cd "$root" && cargo build --release -q -p tessera_cli)
tessera="$root/target/release/tessera"

# the kit's step counts per workload and size
steps() {
  case "$1:$2" in
    long-attraction:10000) echo 300 ;; long-attraction:100000) echo 100 ;;
    *:10000) echo 2000 ;; *:100000) echo 400 ;; *:1000000) echo 100 ;;
    *) echo 100 ;;
  esac
}
rate() { sed -n 's/.*particle_steps_per_s=\([0-9.e+-]*\).*/\1/p' | tail -1; }

echo "| workload | N | steps | cores | LAMMPS particle-steps/s | Tessera particle-steps/s | Tessera / LAMMPS |"
echo "|---|---|---|---|---|---|---|"
for w in hertz-short hertz-short-table long-attraction; do
  for n in $sizes; do
    [ "$w" = long-attraction ] && [ "$n" -gt 100000 ] && continue
    s=$(steps "$w" "$n")
    for t in $threads; do
      lammps=$("$peers/run_lammps.sh" "$w" "$n" "$s" "$t" 2>/dev/null | rate)
      ours=$("$tessera" bench "$w" --n "$n" --steps "$s" --threads "$t" | rate)
      ratio=$(python3 -c "print(f'{$ours / $lammps:.2f}')")
      echo "| $w | $n | $s | $t | $lammps | $ours | $ratio |"
    done
  done
done

# the tissue beside the kit's W1 at its size, from the same run: what a
# particle-step of the bundled layer costs against the benchmark's
echo
echo "| Tessera workload | N | steps | cores | particle-steps/s | simulated s per wall s | tissue / W1 |"
echo "|---|---|---|---|---|---|---|"
tissue_n=15180
for t in $threads; do
  tissue=$("$tessera" bench epithelium --steps 400 --threads "$t")
  w1=$("$tessera" bench hertz-short --n "$tissue_n" --steps 400 --threads "$t" | rate)
  ours=$(echo "$tissue" | rate)
  simulated=$(echo "$tissue" | sed -n 's/.*sim_seconds_per_s=\([0-9.e+-]*\).*/\1/p')
  ratio=$(python3 -c "print(f'{$ours / $w1:.2f}')")
  echo "| epithelium (Fig 10a, compression) | $tissue_n | 400 | $t | $ours | $simulated | $ratio |"
  echo "| hertz-short (W1) | $tissue_n | 400 | $t | $w1 | | |"
done
