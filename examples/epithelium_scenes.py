#!/usr/bin/env python3
"""Writes the epithelium scenes of Figs 10a-d (examples/epithelium_fig10{a,b,c,d}.json),
of Figs 11a-d (examples/epithelium_fig11{a,b,c,d}.json) and of Fig 9
(examples/epithelium_fig9.json, whose grid is examples/epithelium_fig9.sweep.json).

Twenty of the paper's cells (a 15 um membrane ring around a 6 um nucleus, grown
by the growth_division rule as in examples/spread_cell.json) in a row on a
basement membrane (a wall of kind BM), between two rigid walls. After growing
and settling, the left wall moves right at the paper's 0.25 um/s and the right
wall stays, to 40% compression of the gap between them, with a picture at 20%
and 40%. The compression runs at masses x100 (dt 1.6e-3 s instead of 2.5e-5 s:
3e5 steps for the 490 s, about 35 minutes on one core).

The four adhesion sets of Fig 10 are its caption's, and so are the four of
Fig 11, the same layer under the same compression. Cell-cell adhesion is the M-M
pair between different cells (k_M^a, delta_M), basement adhesion the M-BM pair
(k_BM^a, delta_BM); both are read with micrometre lengths, as in
examples/spread_cell.json (under k alpha they are 1e-17 N and do nothing:
docs/units.md). delta_M is also the membrane kind's influence radius.

Fig 9 lays three of the same cells on a basement membrane with no side walls and
lets them spread for 500 s, with delta_BM = 2 um and delta_M = 0.2 um as its
caption says, under the paper2015 reading. Its cells grow slowly (1e-8 m/s for
30 s, a hundredth of the Fig 10 scenes' rate), so that the cytoplasm, whose
contacts relax in about beta / k = 16 s, is not left compressed when growth
stops; both phases run at masses x100 under the implicit drag. It has no
membrane_insertion: under paper2015 the membrane holds no tension to relax,
and the rule adds membrane without bound (docs/experiments/epithelium_fig9.md).
Its sweep varies k_M^a and k_BM^a over the caption's grid.

In all five scenes the cytoplasm and nucleoplasm reach 0.5 um (Table 1: 2 um),
the shortest influence radius with which a cell keeps its shape for minutes
(docs/experiments/spread_fig4.md, docs/experiments/epithelium_fig10.md).

    python3 examples/epithelium_scenes.py        # rewrites the nine scenes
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

# Fig 11, the adhesions' influence on the shape of the buckle, in the same
# order. The caption names the cell-cell range delta_BM in (a) and (b): read
# as delta_M, the range it gives beside k_M^a. It gives (d) no cell-cell
# values: read as (b)'s strong cell-cell adhesion, 1e-9 N/m and 0.1 um.
FIG11_SETS = {
    "a": (1e-11, 0.1e-6, 1e-11, 0.1e-6, "weak BM and weak cell-cell adhesion"),
    "b": (1e-11, 0.1e-6, 1e-9, 0.1e-6, "weak BM and strong cell-cell adhesion"),
    "c": (1e-9, 0.3e-6, 1e-11, 0.1e-6, "strong BM and weak cell-cell adhesion"),
    "d": (1e-9, 0.3e-6, 1e-9, 0.1e-6, "strong BM and strong cell-cell adhesion"),
}
FIGURES = {"10": SETS, "11": FIG11_SETS}
PAGES = {"10": "docs/experiments/epithelium_fig10.md", "11": "docs/experiments/epithelium_fig11.md"}


def row(count, pitch=PITCH):
    """`count` cells side by side, centred on x = 0, each resting just above a
    floor at y = -(RADIUS + 0.2) um."""
    half = count * pitch / 2
    return [
        {"cell": {"id": i + 1, "centre": [round(-half + pitch / 2 + i * pitch, 4), 0], "radius": RADIUS,
                  "nucleus_radius": 3.0, "membrane_spacing": 0.3, "cytoplasm": 726, "nucleoplasm": 37}}
        for i in range(count)
    ]


def layer(name, description, k_bm, d_bm, k_m, d_m, count):
    """A row of `count` cells on a basement-membrane wall, with the two
    adhesions: M-BM (k_BM^a, delta_BM) and M-M between different cells
    (k_M^a, delta_M), both read with micrometre lengths."""
    return {
        "version": 1,
        "name": name,
        "description": description,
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
        "builders": row(count),
        "walls": [{"name": "bm", "kind": "BM", "normal": [0, 1], "point": [0, FLOOR]}],
    }


# delta_C = delta_N = 0.5 um (Table 1: 2 um): with 2 um the cytoplasm contracts
# away from its membrane within seconds, and a minutes-long run measures that
# collapse (docs/experiments/spread_fig4.md, epithelium_fig10.md)
SHORT_RANGE = {"C": {"influence_radius": 0.5e-6}, "N": {"influence_radius": 0.5e-6}}
# the compression's masses: x100 makes the paper's 490 s 3e5 steps instead of 2e7
COMPRESSION_MASS = 100
GROWTH = {"rule": "growth_division",
          "params": {"rate": 1e-6, "max_membrane_strain": 0.02, "targets": {"C": 726, "N": 37}},
          "every": 10, "phases": ["grow"]}
FLOOR = -(RADIUS + 0.2)


# the layer figures whose scenes use the paper2015 reading (docs/units.md), with
# their grown particles returned to the kind's radius, as examples/round_cell.json;
# the Fig 9 row (fig9 below) uses it too
UNDER_PAPER2015 = {"10"}
GROWN_TO_KIND_RADIUS = {**GROWTH, "params": {**GROWTH["params"], "end_at_kind_radius": True}}
PAPER2015 = (
    "The law is the paper2015 reading (F^a only in contact and inside one cell, k alpha; the basement "
    "membrane outside eq 11's drag neighbours; docs/units.md), and each grown particle returns to its "
    "kind's radius (end_at_kind_radius)."
)
DEPARTURE = (
    "The law departs from the paper2015 reading of docs/units.md: its results are of the reading named "
    "here, and it is not yet rerun under paper2015 (with growth_division's end_at_kind_radius, without "
    "which a grown cell swells under it: +12% of its area in 18 s, docs/units.md)."
)


def scene(figure, letter):
    k_bm, d_bm, k_m, d_m, claim = FIGURES[figure][letter]
    half = CELLS * PITCH / 2
    description = (
        f"Fig {figure}{letter}: {claim} (the paper). Twenty of the paper's cells on a basement membrane, "
        f"compressed from the left at {SPEED} um/s to 40%. k_BM^a = {k_bm:g} N/m, delta_BM = {d_bm * 1e6:g} um, "
        f"k_M^a = {k_m:g} N/m, delta_M = {d_m * 1e6:g} um, both adhesions read with micrometre lengths; "
        "Table 4 round-cell values otherwise, with E_M = 1e7 Pa and delta_NM = 0.2 um as in "
        "examples/spread_cell.json. summary.json reports buckles, max_height_um and detached_cells; "
        f"written by examples/epithelium_scenes.py, see {PAGES[figure]}."
        " "
        + (PAPER2015 if figure in UNDER_PAPER2015 else DEPARTURE)
    )
    s = layer(f"epithelium_fig{figure}{letter}", description, k_bm, d_bm, k_m, d_m, CELLS)
    s["kinds"]["set"].update(SHORT_RANGE)
    if figure in UNDER_PAPER2015:
        s["law"] = {"reading": "paper2015"}
    s["walls"] += [
        {"name": "left", "normal": [1, 0], "point": [-half, 0]},
        {"name": "right", "normal": [-1, 0], "point": [half, 0]},
    ]
    s["rules"] = [GROWN_TO_KIND_RADIUS if figure in UNDER_PAPER2015 else GROWTH]
    s["protocol"] = [
        {"name": "grow", "stop": {"time": 0.2}},
        {"name": "settle", "stop": {"time": 0.3}},
        {"name": "strain_20", "walls": {"left": [SPEED, 0]}, "mass_scale": COMPRESSION_MASS,
         "stop": {"compression": {"wall": "left", "opposite": "right", "strain": 0.2}}},
        {"name": "strain_40", "mass_scale": COMPRESSION_MASS,
         "stop": {"compression": {"wall": "left", "opposite": "right", "strain": 0.4}}},
    ]
    s["outputs"] = {
        "frames": {"time": 5.0},
        "metrics": {"time": 0.5},
        "images": {"phase_ends": True, "colour_by": "cell", "width_px": 2000},
        "checkpoint": {"time": 5.0},
    }
    return s


FIG9_CELLS = 3
FIG9_SPREAD = 500.0  # s
FIG9_GROWTH = 30.0  # s
FIG9_GROWTH_RATE = 1e-8  # m/s


def fig9():
    """Fig 9's layer at the middle of its grid (k_M^a = 5e-10, k_BM^a = 5e-11 N/m)."""
    description = (
        f"Fig 9: {FIG9_CELLS} of the paper's cells on a basement membrane, grown slowly ({FIG9_GROWTH_RATE:g} m/s "
        f"for {FIG9_GROWTH:g} s, so that growth leaves no compressed cytoplasm behind) and spread for "
        f"{FIG9_SPREAD:g} s, both at masses x100 under the implicit drag; delta_BM = 2 um, delta_M = 0.2 um, "
        "k_BM^a = 5e-11 N/m and k_M^a = 5e-10 N/m (the middle of the caption's grid, "
        "examples/epithelium_fig9.sweep.json), both adhesions read with micrometre lengths; "
        "delta_C = delta_N = 0.5 um. No membrane_insertion: under paper2015 the membrane holds no "
        "tension for it to relax, and it adds membrane without bound. summary.json reports "
        "height_over_width_mean; written by examples/epithelium_scenes.py, see "
        "docs/experiments/epithelium_fig9.md."
        " "
        + PAPER2015
    )
    s = layer("epithelium_fig9", description, 5e-11, 2e-6, 5e-10, 0.2e-6, FIG9_CELLS)
    s["kinds"]["set"].update(SHORT_RANGE)
    s["law"] = {"reading": "paper2015"}
    s["rules"] = [{**GROWN_TO_KIND_RADIUS, "params": {**GROWN_TO_KIND_RADIUS["params"], "rate": FIG9_GROWTH_RATE}}]
    s["protocol"] = [
        {"name": "grow", "mass_scale": 100, "integrator": "implicit_drag", "stop": {"time": FIG9_GROWTH}},
        {"name": "spread", "mass_scale": 100, "integrator": "implicit_drag", "stop": {"time": FIG9_SPREAD}},
    ]
    s["outputs"] = {
        "frames": {"time": 50.0},
        "metrics": {"time": 10.0},
        "images": {"phase_ends": True, "colour_by": "cell", "width_px": 1600},
    }
    return s


def fig9_sweep():
    return {
        "version": 1,
        "name": "epithelium_fig9",
        "scene": "epithelium_fig9.json",
        "sets": [],
        "grid": [
            {"path": "interactions.pairs[1].attraction_stiffness", "label": "k_M_N_per_m",
             "values": [1e-10, 5e-10, 1e-9]},
            {"path": "interactions.pairs[0].attraction_stiffness", "label": "k_BM_N_per_m",
             "values": [1e-11, 5e-11, 1e-10]},
        ],
    }


if __name__ == "__main__":
    here = pathlib.Path(__file__).parent
    for figure, sets in FIGURES.items():
        for letter in sets:
            path = here / f"epithelium_fig{figure}{letter}.json"
            path.write_text(json.dumps(scene(figure, letter), indent=2) + "\n")
            print(path)
    for name, content in [("epithelium_fig9.json", fig9()), ("epithelium_fig9.sweep.json", fig9_sweep())]:
        path = here / name
        path.write_text(json.dumps(content, indent=2) + "\n")
        print(path)
