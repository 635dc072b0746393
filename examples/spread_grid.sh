#!/usr/bin/env bash
# The Fig 4 grid: examples/spread_cell.json over delta_BM in {2, 4, 6} um and
# k_BM in {1e-11, 5e-11, 1e-10} N/m. Runs each cell into runs/spread_grid/ and
# prints the final basement-membrane contact length, height and aspect ratio
# as a Markdown table (docs/examples/spread_cell.md holds our run of it).
#
#   bash examples/spread_grid.sh            # 9 runs, about 50 s each on one core
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p tessera_cli
out=runs/spread_grid
mkdir -p "$out"
echo "| delta_BM (um) | k_BM (N/m) | BM contact (um) | height (um) | aspect ratio | seepage |"
echo "|---|---|---|---|---|---|"
for delta in 2 4 6; do
  for k in 1e-11 5e-11 1e-10; do
    dir="$out/delta${delta}_k${k}"
    rm -rf "$dir"
    ./target/release/tessera run examples/spread_cell.json --out "$dir" \
      --set "interactions.pairs[0].influence_radius=${delta}e-6" \
      --set "interactions.pairs[0].attraction_stiffness=$k" > "$dir.log" 2>&1
    python3 - "$dir/cells.csv" "$delta" "$k" <<'PY'
import csv, sys
last = list(csv.DictReader(open(sys.argv[1])))[-1]
print("| %s | %s | %.2f | %.2f | %.4f | %s |" % (sys.argv[2], sys.argv[3],
      float(last["bm_contact_length_m"]) * 1e6, float(last["height_m"]) * 1e6,
      float(last["aspect_ratio"]), last["seepage"]))
PY
  done
done
