//! Bad input: a table of malformed scenes, each rejected with exit code 2 and a
//! message that names the field path; and random mutations of a valid scene,
//! none of which may panic.

mod common;

use rand::{RngExt, SeedableRng};
use serde_json::{Value, json};

use common::{SMALL_SCENE, write_scene};

/// (what is wrong, `--set` overrides, the path the message must name)
const CASES: &[(&str, &[&str], &str)] = &[
    ("wrong version", &["version=2"], "version"),
    ("missing version", &["version=null"], "version"),
    ("dimension 4", &["dimension=4"], "dimension"),
    ("dimension as text", &["dimension=\"two\""], "dimension"),
    ("unknown top-level field", &["colour=1"], "colour"),
    ("unknown length unit", &["length_unit=\"mm\""], "length_unit"),
    ("unknown base kinds", &["kinds.base=\"table9\""], "kinds.base"),
    ("unknown material", &["kinds.materials=[\"table5\"]"], "kinds.materials[0]"),
    ("unknown kind field", &["kinds.set.C.stiffness=1"], "kinds.set.C.stiffness"),
    ("negative radius", &["kinds.set.C.radius=-1e-6"], "kinds.set.C.radius"),
    ("poisson ratio above 0.5", &["kinds.set.C.poisson_ratio=0.7"], "kinds.set.C.poisson_ratio"),
    ("new kind without like", &["kinds.set.F.radius=1e-7"], "kinds.set.F.like"),
    ("like an unknown kind", &["kinds.set.F.like=\"Q\""], "kinds.set.F.like"),
    ("rigid and E both given", &["kinds.set.C.rigid=true", "kinds.set.C.youngs_modulus=1"], "kinds.set.C"),
    ("unknown attraction reading", &["law.attraction_units=\"cgs\""], "law.attraction_units"),
    ("pair with an unknown kind", &["interactions.pairs[0].kinds=[\"C\",\"Q\"]"], "interactions.pairs[0].kinds[1]"),
    (
        "negative pair override",
        &["interactions.pairs[0].influence_radius=-1"],
        "interactions.pairs[0].influence_radius",
    ),
    ("removing a pair the base lacks", &["interactions.remove=[[\"C\",\"P\"]]"], "interactions.remove[0]"),
    ("unknown relation", &["interactions.pairs[0].relation=\"same\""], "interactions.pairs[0].relation"),
    ("particle of an unknown kind", &["particles[0].kind=\"Q\""], "particles[0].kind"),
    ("particle with 3 components in 2D", &["particles[0].position=[1,2,3]"], "particles[0].position"),
    ("particle radius zero", &["particles[0].radius=0"], "particles[0].radius"),
    ("lattice count of wrong length", &["builders[0].lattice.count=[8]"], "builders[0].lattice.count"),
    ("lattice spacing negative", &["builders[0].lattice.spacing=-0.5"], "builders[0].lattice.spacing"),
    ("lattice jitter too large", &["builders[0].lattice.jitter=1.5"], "builders[0].lattice.jitter"),
    ("lattice too large", &["builders[0].lattice.count=[100000,100000]"], "builders[0].lattice.count"),
    ("unknown builder", &["builders[0]={\"hexagon\": {}}"], "builders[0]"),
    (
        "random box too dense",
        &["builders[0]={\"random_box\": {\"kind\": \"C\", \"min\": [0,0], \"max\": [1,1], \"count\": 500}}"],
        "builders[0].random_box.count",
    ),
    (
        "random ball inner radius too large",
        &[
            "builders[0]={\"random_ball\": {\"kind\": \"C\", \"centre\": [0,0], \"radius\": 2, \"inner_radius\": 3, \"count\": 5}}",
        ],
        "builders[0].random_ball.inner_radius",
    ),
    ("wall velocity with 3 components", &["walls[1].velocity=[0,0,1]"], "walls[1].velocity"),
    ("zero wall normal", &["walls[0].normal=[0,0]"], "walls[0].normal"),
    ("duplicate wall name", &["walls[1].name=\"floor\""], "walls[1].name"),
    ("wall of an unknown kind", &["walls[0].kind=\"Q\""], "walls[0].kind"),
    ("safety above one", &["numerics.time_step.safety=1.5"], "numerics.time_step.safety"),
    ("negative dt", &["numerics.time_step.dt=-1e-6"], "numerics.time_step.dt"),
    ("dt above the critical step", &["numerics.time_step.dt=1"], "numerics.time_step.dt"),
    ("unknown integrator", &["numerics.integrator=\"rk4\""], "numerics.integrator"),
    ("overdamped without medium drag", &["numerics.integrator=\"overdamped\""], "kinds.set.C.medium_drag"),
    ("negative skin", &["numerics.skin=-1"], "numerics.skin"),
    ("empty protocol", &["protocol=[]"], "protocol"),
    ("phase without a stop", &["protocol[0].stop={}"], "protocol[0].stop"),
    ("negative phase mass scale", &["protocol[1].mass_scale=-1"], "protocol[1].mass_scale"),
    ("phase safety above one", &["protocol[1].safety=1.5"], "protocol[1].safety"),
    ("phase safety with a fixed dt", &["numerics.time_step.dt=1e-6", "protocol[1].safety=0.5"], "protocol[1].safety"),
    (
        "a fixed dt above a lighter phase's critical step",
        &["numerics.time_step.dt=1e-5", "protocol[1].mass_scale=0.01"],
        "protocol[1].mass_scale",
    ),
    ("phase moving an unknown wall", &["protocol[1].walls={\"lid\": [0,-1]}"], "protocol[1].walls"),
    ("compression strain of 1.5", &["protocol[1].stop.compression.strain=1.5"], "protocol[1].stop.compression.strain"),
    ("compression by a wall that does not move", &["protocol[1].walls={}"], "protocol[1].stop.compression.wall"),
    (
        "compression towards itself",
        &["protocol[1].stop.compression.opposite=\"plate\""],
        "protocol[1].stop.compression.opposite",
    ),
    ("metrics with both steps and time", &["outputs.metrics={\"steps\": 10, \"time\": 1}"], "outputs.metrics"),
    ("frames every 0 steps", &["outputs.frames={\"steps\": 0}"], "outputs.frames.steps"),
    ("image width too large", &["outputs.images.width_px=100000"], "outputs.images.width_px"),
    ("unknown colouring", &["outputs.images.colour_by=\"rainbow\""], "outputs.images.colour_by"),
    ("unknown rule", &["rules=[{\"rule\": \"mitosis\"}]"], "rules[0].rule"),
    (
        "cell whose nucleus fills it",
        &[
            "builders[0]={\"cell\": {\"id\": 1, \"centre\": [0,0], \"radius\": 3, \"nucleus_radius\": 2.9, \"cytoplasm\": 10}}",
        ],
        "builders[0].cell.nucleus_radius",
    ),
    (
        "rule parameter of the wrong type",
        &["rules=[{\"rule\": \"growth_division\", \"params\": {\"rate\": \"fast\"}}]"],
        "rules[0].params.rate",
    ),
    (
        "rule parameter out of range",
        &["rules=[{\"rule\": \"growth_division\", \"params\": {\"rate\": -1}}]"],
        "rules[0].params.rate",
    ),
    (
        "rule in an unknown phase",
        &["rules=[{\"rule\": \"growth_division\", \"params\": {\"rate\": 1e-6}, \"phases\": [\"grow\"]}]"],
        "rules[0].phases[0]",
    ),
    (
        "kind length written in micrometres in a micrometre scene",
        &["length_unit=\"um\"", "kinds.set.C={\"influence_radius\": 2}"],
        "kinds.set.C.influence_radius",
    ),
    (
        "pair length written in micrometres in a micrometre scene",
        &["length_unit=\"um\"", "interactions.pairs=[{\"kinds\": [\"M\", \"BM\"], \"influence_radius\": 3}]"],
        "interactions.pairs[0].influence_radius",
    ),
    (
        "periodic box too small for the reach",
        &["periodic={\"origin\": [0, 0], \"lengths\": [1e-6, 1e-6]}"],
        "periodic.lengths[0]",
    ),
    (
        "periodic box of the wrong dimension",
        &["periodic={\"origin\": [0, 0, 0], \"lengths\": [1, 1]}"],
        "periodic.origin",
    ),
    (
        "rule named twice",
        &[
            "rules=[{\"rule\": \"growth_division\", \"params\": {\"rate\": 1e-6}}, {\"rule\": \"growth_division\", \"params\": {\"rate\": 2e-6}}]",
        ],
        "rules[1].rule",
    ),
    (
        "rule on an unknown kind",
        &["rules=[{\"rule\": \"growth_division\", \"params\": {\"rate\": 1e-6}, \"kinds\": [\"Q\"]}]"],
        "rules[0].kinds[0]",
    ),
    (
        "rule narrowed to kinds it never acts on",
        &[
            "rules=[{\"rule\": \"contact_switch\", \"params\": {\"from\": \"C\", \"to\": \"N\", \"threshold\": 0}, \"kinds\": [\"M\"]}]",
        ],
        "rules[0].params.from",
    ),
];

#[test]
fn every_malformed_scene_names_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "small.json", SMALL_SCENE);
    tessera_cli::check(&scene, &[], None).expect("the base scene is valid");
    assert!(CASES.len() >= 30);
    for (what, sets, path) in CASES {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = tessera_cli::check(&scene, &sets, None).expect_err(what);
        assert_eq!(e.exit_code(), 2, "{what}: {e}");
        let message = e.to_string();
        assert!(
            message.starts_with(&format!("{path}:")),
            "{what}: expected the message to start with `{path}:`, got `{message}`"
        );
    }
}

#[test]
fn malformed_files_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    for (text, expect) in [
        ("{\"version\": 1,", "not valid JSON (line 1"),
        ("[1, 2]", "a scene is a JSON object"),
        ("{\"version\": 1, \"dimension\": 2}", "missing field `protocol`"),
    ] {
        let scene = write_scene(dir.path(), "bad.json", text);
        let e = tessera_cli::check(&scene, &[], None).expect_err(text);
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(expect), "{text}: {e}");
    }
    let e = tessera_cli::check(&dir.path().join("missing.json"), &[], None).unwrap_err();
    assert!(e.to_string().contains("cannot read the scene"), "{e}");
    let scene = write_scene(dir.path(), "small.json", SMALL_SCENE);
    let e = tessera_cli::check(&scene, &["walls[7].velocity=[0,0]".into()], None).unwrap_err();
    assert!(e.to_string().starts_with("--set walls[7].velocity"), "{e}");
}

/// Replaces one random node of `v` by a random value.
fn mutate(v: &mut Value, rng: &mut rand_pcg::Pcg64Mcg) {
    let replacements = [
        json!(null),
        json!(-1),
        json!(0),
        json!(0.5),
        json!(3),
        json!(1e300),
        json!(-1e-300),
        json!("x"),
        json!("C"),
        json!([]),
        json!([1.0, 2.0]),
        json!([1.0, 2.0, 3.0]),
        json!({}),
        json!(true),
    ];
    let mut node = v;
    loop {
        let children = match node {
            Value::Object(m) => m.len(),
            Value::Array(a) => a.len(),
            _ => 0,
        };
        if children == 0 || rng.random::<f64>() < 0.3 {
            break;
        }
        let k = rng.random_range(0..children);
        node = match node {
            Value::Object(m) => m.values_mut().nth(k).unwrap(),
            Value::Array(a) => &mut a[k],
            _ => unreachable!(),
        };
    }
    *node = replacements[rng.random_range(0..replacements.len())].clone();
}

#[test]
fn random_mutations_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let base: Value = serde_json::from_str(SMALL_SCENE).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2026);
    let (mut accepted, mut rejected) = (0, 0);
    for case in 0..300 {
        let mut v = base.clone();
        for _ in 0..rng.random_range(1..4) {
            mutate(&mut v, &mut rng);
        }
        let scene = write_scene(dir.path(), "mutant.json", &v.to_string());
        match std::panic::catch_unwind(|| tessera_cli::check(&scene, &[], None)) {
            Ok(Ok(_)) => accepted += 1,
            Ok(Err(e)) => {
                assert!(matches!(e.exit_code(), 2), "case {case}: {e}");
                rejected += 1;
            }
            Err(_) => panic!("case {case} panicked on scene {v}"),
        }
    }
    assert!(
        rejected > 100 && accepted >= 5,
        "the mutations must exercise both outcomes ({accepted} accepted, {rejected} rejected)"
    );
}
