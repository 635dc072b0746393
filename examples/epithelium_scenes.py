#!/usr/bin/env python3
"""Writes the epithelium scenes of Figs 10a-d: examples/epithelium_fig10{a,b,c,d}.json.

Twenty of the paper's cells (a 15 um membrane ring around a 6 um nucleus, grown
by the growth_division rule as in examples/spread_cell.json) in a row on a
basement membrane (a wall of kind BM), between two rigid walls. After growing
and settling, the left wall moves right and the right wall stays, to 40%
compression of the gap between them, with a picture at 20% and 40%.

The four adhesion sets are the Fig 10 caption's. Cell-cell adhesion is the M-M
pair between different cells (k_M^a, delta_M), basement adhesion the M-BM pair
(k_BM^a, delta_BM); both are read with micrometre lengths, as in
examples/spread_cell.json (under k alpha they are 1e-17 N and do nothing:
docs/units.md). delta_M is also the membrane kind's influence radius.

    python3 examples/epithelium_scenes.py        # rewrites the four scenes
"""
import json
import pathlib

CELLS = 20
RADIUS = 7.5  # um, membrane ring
PITCH = 2 * RADIUS + 0.3  # um, centre to centre: the rings just apart
SPEED = 0.25  # um/s, the paper's rate

# Fig 10: (k_BM^a N/m, delta_BM m, k_M^a N/m, delta_M m, what the paper shows)
SETS = {
    "a": (1e-11, 0.3e-6, 5e-10, 0.2e-6, "control: at 40% compression a single buckle"),
    "b": (1e-10, 0.4e-6, 5e-10, 0.2e-6, "strong BM adhesion: no buckle, columnar cells"),
    "c": (1e-12, 0.2e-6, 5e-12, 0.1e-6, "weak BM and cell-cell adhesion: three buckles"),
    # the caption repeats k_M^a = 5e-10 N/m and gives delta = 0.1 um for the
    # weakened cell-cell adhesion; read as delta_M = 0.1 um
    "d": (5e-10, 0.2e-6, 5e-10, 0.1e-6, "strong BM, weak cell-cell adhesion: a cell buds out of the layer"),
}


def scene(letter):
    k_bm, d_bm, k_m, d_m, claim = SETS[letter]
    half = CELLS * PITCH / 2
    floor = -(RADIUS + 0.2)
    cells = [
        {"cell": {"id": i + 1, "centre": [round(-half + PITCH / 2 + i * PITCH, 4), 0], "radius": RADIUS,
                  "nucleus_radius": 3.0, "membrane_spacing": 0.3, "cytoplasm": 726, "nucleoplasm": 37}}
        for i in range(CELLS)
    ]
    return {
        "version": 1,
        "name": f"epithelium_fig10{letter}",
        "description": (
            f"Fig 10{letter}: {claim} (the paper). Twenty of the paper's cells on a basement membrane, "
            f"compressed from the left at {SPEED} um/s to 40%. k_BM^a = {k_bm:g} N/m, delta_BM = {d_bm * 1e6:g} um, "
            f"k_M^a = {k_m:g} N/m, delta_M = {d_m * 1e6:g} um, both adhesions read with micrometre lengths; "
            "Table 4 round-cell values otherwise, with E_M = 1e7 Pa and delta_NM = 0.2 um as in "
            "examples/spread_cell.json. summary.json reports buckles, max_height_um and detached_cells; "
            "written by examples/epithelium_scenes.py, see docs/experiments/epithelium_fig10.md."
        ),
        "dimension": 2,
        "seed": 1,
        "length_unit": "um",
        "kinds": {
            "materials": ["table4_round_E1.5kPa"],
            "set": {"M": {"youngs_modulus": 1e7, "influence_radius": d_m}, "NM": {"influence_radius": 0.2e-6}},
        },
        "law": {"attraction_units": "si_without_radius"},
        "interactions": {"pairs": [
            {"kinds": ["M", "BM"], "attraction_stiffness": k_bm, "influence_radius": d_bm,
             "attraction_units": "micrometre_lengths"},
            {"kinds": ["M", "M"], "relation": "other_cell", "attraction_stiffness": k_m, "influence_radius": d_m,
             "attraction_units": "micrometre_lengths"},
        ]},
        "builders": cells,
        "walls": [
            {"name": "bm", "kind": "BM", "normal": [0, 1], "point": [0, floor]},
            {"name": "left", "normal": [1, 0], "point": [-half, 0]},
            {"name": "right", "normal": [-1, 0], "point": [half, 0]},
        ],
        "rules": [
            {"rule": "growth_division",
             "params": {"rate": 1e-6, "max_membrane_strain": 0.02, "targets": {"C": 726, "N": 37}},
             "every": 10, "phases": ["grow"]},
        ],
        "protocol": [
            {"name": "grow", "stop": {"time": 0.2}},
            {"name": "settle", "stop": {"time": 0.3}},
            {"name": "strain_20", "walls": {"left": [SPEED, 0]},
             "stop": {"compression": {"wall": "left", "opposite": "right", "strain": 0.2}}},
            {"name": "strain_40", "stop": {"compression": {"wall": "left", "opposite": "right", "strain": 0.4}}},
        ],
        "outputs": {
            "frames": {"time": 5.0},
            "metrics": {"time": 0.5},
            "images": {"phase_ends": True, "colour_by": "cell", "width_px": 2000},
            "checkpoint": {"time": 5.0},
        },
    }


if __name__ == "__main__":
    here = pathlib.Path(__file__).parent
    for letter in SETS:
        path = here / f"epithelium_fig10{letter}.json"
        path.write_text(json.dumps(scene(letter), indent=2) + "\n")
        print(path)
