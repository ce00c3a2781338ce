//! A generated corpus of bad input, run through the binary: every study key with values of the
//! wrong type, out of its range, non-finite or enormous; every terrain kind's keys; malformed
//! TOML; bad `[sweep]`, `[[variant]]` and `[sample]` entries; studies too big to run; bad
//! measured profiles; bad result files and arguments for the analysis commands. Every case must
//! exit 2 (or 1 where reading a file fails), never panic, name the file (and, for a key, its
//! dotted name), and leave nothing but its inputs behind. A hang fails after a timeout.
//!
//! Values inside a parameter's physical range are not bad input and are not in the corpus
//! (nor are values a sweep or a sample puts out of range: such a design runs as `invalid`).

use hydrogas::study::spec::Model;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use toml::Value;

/// A child still running after this long is killed and its case fails.
const TIMEOUT: Duration = Duration::from_secs(30);
/// Parallel children.
const WORKERS: usize = 2;

/// Something a case puts in its directory before it runs.
#[derive(Clone, Debug)]
enum Input {
    File(Vec<u8>),
    Dir,
}

#[derive(Clone, Debug)]
struct Case {
    name: String,
    /// Relative path → what is there.
    inputs: Vec<(String, Input)>,
    /// The command line; `{dir}` is the case's directory.
    args: Vec<String>,
    /// Accepted exit statuses.
    exits: Vec<i32>,
    /// Each group: stderr contains at least one of its strings (`{dir}` substituted).
    names: Vec<Vec<String>>,
}

impl Case {
    fn new(name: impl Into<String>, args: &[&str]) -> Case {
        Case {
            name: name.into(),
            inputs: Vec::new(),
            args: args.iter().map(|s| s.to_string()).collect(),
            exits: vec![2],
            names: Vec::new(),
        }
    }
    fn input(mut self, path: &str, input: Input) -> Case {
        self.inputs.push((path.to_string(), input));
        self
    }
    fn file(self, path: &str, bytes: impl Into<Vec<u8>>) -> Case {
        self.input(path, Input::File(bytes.into()))
    }
    /// Stderr names one of these.
    fn names(mut self, any_of: &[&str]) -> Case {
        self.names
            .push(any_of.iter().map(|s| s.to_string()).collect());
        self
    }
    fn exits(mut self, exits: &[i32]) -> Case {
        self.exits = exits.to_vec();
        self
    }
}

/// `check` of a study file with this text; stderr must name the file and, when given, one of
/// the keys.
fn study_case(name: impl Into<String>, text: impl Into<Vec<u8>>, keys: &[&str]) -> Case {
    let c = Case::new(name, &["check", "{dir}/study.toml"])
        .file("study.toml", text)
        .names(&["{dir}/study.toml"]);
    if keys.is_empty() {
        c
    } else {
        c.names(keys)
    }
}

/// The same study through `run` on the CPU engine, which must fail as `check` does and write
/// no output.
fn as_run(c: &Case) -> Case {
    let mut r = c.clone();
    r.name = format!("{}/run", c.name);
    r.args = [
        "run",
        "{dir}/study.toml",
        "-o",
        "{dir}/out.arrow",
        "--backend",
        "cpu",
        "-q",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    r
}

const HEADER: &str = "[study]\nname = \"bad-input\"\n\n";

/// The whole parameter tree with its defaults, as a study writes it.
fn defaults() -> toml::Table {
    match Value::try_from(Model::default()).unwrap() {
        Value::Table(t) => t,
        _ => unreachable!(),
    }
}

/// Every leaf of a tree, by dotted path.
fn leaves(t: &toml::Table, prefix: &str, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) => leaves(sub, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

fn set(t: &mut toml::Table, path: &str, v: Value) {
    let mut segs: Vec<&str> = path.split('.').collect();
    let last = segs.pop().unwrap();
    let mut table = t;
    for s in segs {
        table = table
            .entry(s.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
    }
    table.insert(last.to_string(), v);
}

fn study_text(tree: &toml::Table) -> String {
    format!("{HEADER}{}", toml::to_string(tree).unwrap())
}

/// The range class of a numeric parameter, from `Model::validate`.
#[derive(Clone, Copy, Debug)]
enum Range {
    Positive,
    NonNegative,
    Unit,
    /// Any finite number (an angle, a position, a height).
    Finite,
    /// A step of at most the stability bound.
    Step,
    /// An enumeration's name.
    Name,
    /// A list of station positions.
    Stations,
    /// An integer count of at least 1 (u32).
    Count,
    /// Any u32 (an index).
    Index,
}

/// A bad value and the keys its error may rightly name.
type Related = (Value, Vec<&'static str>);

/// A terrain kind: its name, a valid table of it, and its keys' classes.
type TerrainKind = (
    &'static str,
    Vec<(&'static str, Value)>,
    Vec<(&'static str, Range)>,
);

/// A terrain case: its name, the kind, the table and the keys its error may name.
type TerrainCase<'a> = (&'a str, &'a str, Vec<(&'a str, Value)>, Vec<&'a str>);

/// Each parameter's range class; bad values beyond the class, each with the keys an error
/// may rightly name (the parameter, or the one its relation is checked on).
fn classify(key: &str) -> Option<(Range, Vec<Related>)> {
    use Range::*;
    let f = Value::Float;
    Some(match key {
        "simulation.dt_s" => (
            Step,
            vec![
                (f(1e300), vec!["simulation.dt_s"]),
                (f(1.0), vec!["simulation.dt_s"]),
            ],
        ),
        "simulation.speed_kmh" | "simulation.terrain_spacing_m" => (Positive, vec![]),
        "simulation.metrics_from_s" | "simulation.duration_s" => (NonNegative, vec![]),
        "vehicle.sprung_mass_kg"
        | "vehicle.unsprung_mass_kg"
        | "vehicle.contact_stiffness_n_per_m"
        | "suspension.arm_length_m"
        | "suspension.piston_area_m2"
        | "suspension.gas_volume_m3"
        | "suspension.linear_stiffness_n_per_m"
        | "suspension.damper.fluid_density_kg_per_m3"
        | "suspension.damper.port_area_m2"
        | "suspension.stops.bump_stiffness_n_per_m"
        | "suspension.stops.rebound_stiffness_n_per_m"
        | "suspension.friction.velocity_scale_mps"
        | "control.pid.sample_rate_hz"
        | "control.pid.valve_time_constant_s"
        | "control.pid.force_ref_n"
        | "in_plane.hull_mass_kg"
        | "in_plane.pitch_inertia_kgm2" => (Positive, vec![]),
        "vehicle.contact_damping_ns_per_m"
        | "suspension.damper.linear_ns_per_m"
        | "suspension.damper.bleed_area_m2"
        | "suspension.damper.bump_area_m2"
        | "suspension.damper.rebound_area_m2"
        | "suspension.damper.relief_area_m2"
        | "suspension.stops.bump_cubic_n_per_m3"
        | "suspension.stops.rebound_cubic_n_per_m3"
        | "suspension.stops.damping_ns_per_m"
        | "suspension.friction.seal_force_n"
        | "control.csky_ns_per_m"
        | "control.cground_ns_per_m"
        | "control.sh_add_crossover_rad_per_s"
        | "control.pid.kp"
        | "control.pid.ki"
        | "control.pid.kd"
        | "in_plane.track_contact_length_m" => (NonNegative, vec![]),
        "control.u_passive" | "control.hybrid_alpha" | "control.pid.u_ff" => (Unit, vec![]),
        "suspension.arm_angle_rebound_rad" => (
            Finite,
            vec![
                (f(-2.0), vec!["suspension.arm_angle_rebound_rad"]),
                (f(0.5), vec!["suspension.arm_angle_rebound_rad"]),
                (f(1e300), vec!["suspension.arm_angle_rebound_rad"]),
            ],
        ),
        "suspension.arm_angle_bump_rad" => (
            Finite,
            vec![
                (f(1.5), vec!["suspension.arm_angle_bump_rad"]),
                (f(1e300), vec!["suspension.arm_angle_bump_rad"]),
                (
                    f(-1.0),
                    vec![
                        "suspension.arm_angle_bump_rad",
                        "suspension.arm_angle_rebound_rad",
                    ],
                ),
            ],
        ),
        "suspension.crank_radius_m" => (
            Positive,
            vec![(
                f(1e300),
                vec!["suspension.crank_radius_m", "suspension.rod_length_m"],
            )],
        ),
        "suspension.rod_length_m" => (Positive, vec![(f(0.1), vec!["suspension.rod_length_m"])]),
        "suspension.piston_offset_m" => (
            Finite,
            vec![(
                f(1e300),
                vec!["suspension.piston_offset_m", "suspension.rod_length_m"],
            )],
        ),
        "suspension.crank_phase_rad" | "in_plane.driver_position_m" => (Finite, vec![]),
        "suspension.precharge_pa" => (
            Positive,
            vec![(f(50_000.0), vec!["suspension.precharge_pa"])],
        ),
        "suspension.ambient_pressure_pa" => (
            NonNegative,
            vec![(
                f(1e300),
                vec!["suspension.ambient_pressure_pa", "suspension.precharge_pa"],
            )],
        ),
        "suspension.polytropic_index" => (
            Positive,
            vec![
                (f(0.9), vec!["suspension.polytropic_index"]),
                (f(2.0), vec!["suspension.polytropic_index"]),
                (f(1e300), vec!["suspension.polytropic_index"]),
            ],
        ),
        "suspension.damper.discharge_coefficient" => (
            Positive,
            vec![
                (f(1.5), vec!["suspension.damper.discharge_coefficient"]),
                (f(1e300), vec!["suspension.damper.discharge_coefficient"]),
            ],
        ),
        "suspension.damper.valve_area_min_m2" => (
            NonNegative,
            vec![(
                f(1e300),
                vec![
                    "suspension.damper.valve_area_min_m2",
                    "suspension.damper.valve_area_max_m2",
                ],
            )],
        ),
        "suspension.damper.valve_area_max_m2" => (Positive, vec![]),
        "suspension.damper.relief_crack_pa" => (
            Positive,
            vec![(
                f(1e300),
                vec![
                    "suspension.damper.relief_crack_pa",
                    "suspension.damper.relief_full_pa",
                ],
            )],
        ),
        "suspension.damper.relief_full_pa" => (
            Positive,
            vec![(f(1e6), vec!["suspension.damper.relief_full_pa"])],
        ),
        "control.c_min_ns_per_m" => (
            NonNegative,
            vec![(
                f(1e300),
                vec!["control.c_min_ns_per_m", "control.c_max_ns_per_m"],
            )],
        ),
        "control.c_max_ns_per_m" => (NonNegative, vec![]),
        "suspension.spring"
        | "suspension.damper.model"
        | "control.law"
        | "control.actuator"
        | "terrain.kind"
        | "terrain.amplitudes" => (Name, vec![]),
        "in_plane.station_positions_m" => (Stations, vec![]),
        _ => return None,
    })
}

/// The bad values of a class, each with the keys the error may name (empty: the key itself).
fn bad_values(range: Range) -> Vec<(&'static str, Value)> {
    use Range::*;
    let f = Value::Float;
    let s = |x: &str| Value::String(x.into());
    let mut v: Vec<(&'static str, Value)> = match range {
        Name => vec![
            ("unknown-name", s("no-such-thing")),
            ("empty-name", s("")),
            ("number", Value::Integer(3)),
            ("boolean", Value::Boolean(true)),
            ("array", Value::Array(vec![s("passive")])),
        ],
        Stations => vec![
            ("empty", Value::Array(vec![])),
            ("rising", Value::Array(vec![f(1.0), f(2.0)])),
            (
                "nine",
                Value::Array((0..9).map(|i| f(4.0 - i as f64)).collect()),
            ),
            ("nan", Value::Array(vec![f(f64::NAN)])),
            ("inf", Value::Array(vec![f(f64::INFINITY), f(0.0)])),
            ("strings", Value::Array(vec![s("front")])),
            ("string", s("2.4, 1.6")),
            ("number", f(2.4)),
        ],
        Count | Index => {
            let mut v = vec![
                ("negative", Value::Integer(-1)),
                ("fraction", f(1.5)),
                ("over-u32", Value::Integer(1 << 32)),
                ("string", s("7")),
                ("boolean", Value::Boolean(true)),
                ("nan", f(f64::NAN)),
            ];
            if let Count = range {
                v.push(("zero", Value::Integer(0)));
            }
            v
        }
        _ => vec![
            ("string", s("text")),
            ("boolean", Value::Boolean(true)),
            ("array", Value::Array(vec![f(1.0)])),
            ("nan", f(f64::NAN)),
            ("inf", f(f64::INFINITY)),
            ("-inf", f(f64::NEG_INFINITY)),
        ],
    };
    match range {
        Positive | Step => {
            v.push(("negative", f(-1.0)));
            v.push(("zero", f(0.0)));
        }
        NonNegative => v.push(("negative", f(-1.0))),
        Unit => {
            v.push(("negative", f(-1.0)));
            v.push(("above-1", f(1.5)));
            v.push(("huge", f(1e300)));
        }
        _ => {}
    }
    v
}

fn label(v: &Value) -> String {
    match v {
        Value::Float(x) => format!("{x:e}"),
        Value::Integer(i) => i.to_string(),
        _ => String::new(),
    }
}

/// Every key of the parameter tree with every bad value of its class.
fn key_cases(out: &mut Vec<Case>) {
    let base = defaults();
    let mut keys = Vec::new();
    leaves(&base, "", &mut keys);
    let mut n = 0usize;
    for (key, default) in &keys {
        let (range, extra) = match classify(key) {
            Some(c) => c,
            // The default course's own keys, classified as every terrain kind's are below.
            None if key.starts_with("terrain.") => continue,
            None => panic!("{key} (default {default}) has no range class in this corpus"),
        };
        let mut values: Vec<(String, Value, Vec<String>)> = bad_values(range)
            .into_iter()
            .map(|(l, v)| (l.to_string(), v, vec![key.clone()]))
            .collect();
        values.extend(extra.into_iter().map(|(v, names)| {
            (
                format!("value-{}", label(&v)),
                v,
                names.iter().map(|s| s.to_string()).collect(),
            )
        }));
        for (l, v, names) in values {
            let mut tree = base.clone();
            set(&mut tree, key, v);
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let c = study_case(format!("key/{key}/{l}"), study_text(&tree), &names);
            if n.is_multiple_of(9) {
                out.push(as_run(&c));
            }
            n += 1;
            out.push(c);
        }
    }
    // [study]
    let study = |body: &str| format!("[study]\n{body}\n");
    for (l, body, key) in [
        ("name-missing", "model = \"quarter-car\"", "name"),
        ("name-number", "name = 3", "study.name"),
        ("name-array", "name = [\"a\"]", "study.name"),
        (
            "model-unknown",
            "name = \"x\"\nmodel = \"tri-car\"",
            "study.model",
        ),
        ("model-number", "name = \"x\"\nmodel = 1", "study.model"),
        ("seed-negative", "name = \"x\"\nseed = -1", "study.seed"),
        ("seed-fraction", "name = \"x\"\nseed = 1.5", "study.seed"),
        ("seed-string", "name = \"x\"\nseed = \"42\"", "study.seed"),
        (
            "description-number",
            "name = \"x\"\ndescription = 4",
            "study.description",
        ),
        (
            "unknown-key",
            "name = \"x\"\nauthor = \"me\"",
            "study.author",
        ),
    ] {
        out.push(study_case(format!("key/study/{l}"), study(body), &[key]));
    }
    // Unknown keys in each section and unknown sections.
    for section in [
        "simulation",
        "vehicle",
        "suspension",
        "suspension.damper",
        "suspension.stops",
        "suspension.friction",
        "control",
        "control.pid",
        "in_plane",
        "terrain",
    ] {
        // A course needs its kind first; the unknown key is then the only problem.
        let kind = if section == "terrain" {
            "kind = \"flat\"\nlength_m = 100\n"
        } else {
            ""
        };
        out.push(study_case(
            format!("key/{section}/unknown-key"),
            format!("{HEADER}[{section}]\n{kind}no_such_key = 1\n"),
            &[&format!("{section}.no_such_key")],
        ));
    }
    out.push(study_case(
        "key/unknown-section",
        format!("{HEADER}[vehicel]\nsprung_mass_kg = 1\n"),
        &["vehicel"],
    ));
}

/// A valid table of each terrain kind, and each key's class within it.
fn terrain_kinds() -> Vec<TerrainKind> {
    use Range::*;
    let f = Value::Float;
    let s = |x: &str| Value::String(x.into());
    let i = Value::Integer;
    let leads = [("lead_in_m", NonNegative), ("lead_out_m", NonNegative)];
    let spectral = [
        ("waviness", Positive),
        ("n_min_cycles_per_m", Positive),
        ("n_max_cycles_per_m", Positive),
        ("length_m", Positive),
        ("fade_m", NonNegative),
        ("realisation", Index),
        ("amplitudes", Name),
    ];
    let with = |mut a: Vec<(&'static str, Range)>, b: &[(&'static str, Range)]| {
        a.extend_from_slice(b);
        a
    };
    vec![
        (
            "flat",
            vec![("length_m", f(50.0))],
            vec![("length_m", Positive)],
        ),
        (
            "sine",
            vec![
                ("wavelength_m", f(4.0)),
                ("amplitude_m", f(0.15)),
                ("waves", i(3)),
            ],
            with(
                vec![
                    ("wavelength_m", Positive),
                    ("amplitude_m", NonNegative),
                    ("waves", Count),
                ],
                &leads,
            ),
        ),
        (
            "haversine",
            vec![
                ("wavelength_m", f(4.0)),
                ("height_m", f(0.1)),
                ("waves", i(3)),
            ],
            with(
                vec![
                    ("wavelength_m", Positive),
                    ("height_m", Finite),
                    ("waves", Count),
                ],
                &leads,
            ),
        ),
        (
            "half-sine-bump",
            vec![("length_m", f(1.0)), ("height_m", f(0.1))],
            with(vec![("length_m", Positive), ("height_m", Finite)], &leads),
        ),
        (
            "trapezoid",
            vec![("ramp_m", f(0.5)), ("top_m", f(1.0)), ("height_m", f(0.1))],
            with(
                vec![
                    ("ramp_m", Positive),
                    ("top_m", NonNegative),
                    ("height_m", Finite),
                ],
                &leads,
            ),
        ),
        (
            "step",
            vec![("height_m", f(0.1))],
            with(vec![("height_m", Finite)], &leads),
        ),
        (
            "pothole",
            vec![("length_m", f(0.5)), ("depth_m", f(0.1))],
            with(
                vec![("length_m", Positive), ("depth_m", NonNegative)],
                &leads,
            ),
        ),
        (
            "iso8608",
            vec![("class", s("C")), ("length_m", f(100.0))],
            with(with(vec![("class", Name)], &spectral), &leads),
        ),
        (
            "rms-elevation",
            vec![("rms_m", f(0.0254)), ("length_m", f(100.0))],
            with(with(vec![("rms_m", Positive)], &spectral), &leads),
        ),
        (
            "measured",
            vec![("file", s("profile.csv"))],
            with(
                vec![
                    ("file", Name),
                    ("start_m", NonNegative),
                    ("length_m", Positive),
                ],
                &leads,
            ),
        ),
    ]
}

/// A valid measured profile, 200 m long.
fn profile_csv() -> String {
    let mut s = String::from("# a measured course\nx_m,z_m\n");
    for k in 0..=2000 {
        let x = k as f64 * 0.1;
        s += &format!("{x},{}\n", 0.05 * (x / 3.0).sin());
    }
    s
}

fn terrain_study(kind: &str, table: &[(&str, Value)]) -> toml::Table {
    let mut tree = toml::Table::new();
    let mut t = toml::Table::new();
    t.insert("kind".into(), Value::String(kind.into()));
    for (k, v) in table {
        t.insert(k.to_string(), v.clone());
    }
    tree.insert("terrain".into(), Value::Table(t));
    tree
}

fn terrain_case(name: String, tree: &toml::Table, keys: &[&str]) -> Case {
    study_case(name, study_text(tree), keys).file("profile.csv", profile_csv())
}

/// Every terrain kind's keys with the bad values of their class; relations and sizes.
fn terrain_cases(out: &mut Vec<Case>) {
    let f = Value::Float;
    let mut n = 0usize;
    for (kind, table, keys) in terrain_kinds() {
        for (key, range) in keys {
            let dotted = format!("terrain.{key}");
            let mut values = bad_values(range);
            if key == "file" {
                // A name is any string here; what it names is tested with the profiles.
                values.retain(|(l, _)| *l != "unknown-name");
            }
            for (l, v) in values {
                let mut tree = terrain_study(kind, &table);
                set(&mut tree, &dotted, v);
                let c = terrain_case(format!("terrain/{kind}/{key}/{l}"), &tree, &[&dotted]);
                if n.is_multiple_of(9) {
                    out.push(as_run(&c));
                }
                n += 1;
                out.push(c);
            }
        }
    }
    // Relations between keys, and values that leave the range only together with another.
    let cases: Vec<TerrainCase> = vec![
        (
            "iso8608/class-and-gd",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("gd_n0_m3", f(1e-6)),
                ("length_m", f(100.0)),
            ],
            vec!["terrain.class", "terrain.gd_n0_m3"],
        ),
        (
            "iso8608/neither-class-nor-gd",
            "iso8608",
            vec![("length_m", f(100.0))],
            vec!["terrain.class", "terrain.gd_n0_m3"],
        ),
        (
            "iso8608/class-unknown",
            "iso8608",
            vec![("class", Value::String("Q".into())), ("length_m", f(100.0))],
            vec!["terrain.class"],
        ),
        (
            "iso8608/gd-negative",
            "iso8608",
            vec![("gd_n0_m3", f(-1e-6)), ("length_m", f(100.0))],
            vec!["terrain.gd_n0_m3"],
        ),
        (
            "iso8608/gd-nan",
            "iso8608",
            vec![("gd_n0_m3", f(f64::NAN)), ("length_m", f(100.0))],
            vec!["terrain.gd_n0_m3"],
        ),
        (
            "iso8608/gd-string",
            "iso8608",
            vec![
                ("gd_n0_m3", Value::String("C".into())),
                ("length_m", f(100.0)),
            ],
            vec!["terrain.gd_n0_m3"],
        ),
        (
            "iso8608/n-max-below-n-min",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("length_m", f(100.0)),
                ("n_max_cycles_per_m", f(0.01)),
            ],
            vec!["terrain.n_max_cycles_per_m"],
        ),
        (
            "iso8608/n-max-above-nyquist",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("length_m", f(100.0)),
                ("n_max_cycles_per_m", f(1e300)),
            ],
            vec!["terrain.n_max_cycles_per_m"],
        ),
        (
            "iso8608/n-min-huge",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("length_m", f(100.0)),
                ("n_min_cycles_per_m", f(1e300)),
            ],
            vec![
                "terrain.n_min_cycles_per_m",
                "terrain.n_max_cycles_per_m",
                "terrain.length_m",
            ],
        ),
        (
            "iso8608/shorter-than-two-wavelengths",
            "iso8608",
            vec![("class", Value::String("C".into())), ("length_m", f(10.0))],
            vec!["terrain.length_m"],
        ),
        (
            "iso8608/fade-over-half",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("length_m", f(100.0)),
                ("fade_m", f(60.0)),
            ],
            vec!["terrain.fade_m"],
        ),
        (
            "iso8608/fade-huge",
            "iso8608",
            vec![
                ("class", Value::String("C".into())),
                ("length_m", f(100.0)),
                ("fade_m", f(1e300)),
            ],
            vec!["terrain.fade_m"],
        ),
        (
            "rms-elevation/band-below-high-pass",
            "rms-elevation",
            vec![
                ("rms_m", f(0.0254)),
                ("length_m", f(100.0)),
                ("n_max_cycles_per_m", f(0.052)),
            ],
            vec!["terrain.n_max_cycles_per_m"],
        ),
        (
            "measured/start-past-end",
            "measured",
            vec![
                ("file", Value::String("profile.csv".into())),
                ("start_m", f(500.0)),
            ],
            vec!["terrain.start_m", "terrain.length_m"],
        ),
        (
            "measured/length-past-end",
            "measured",
            vec![
                ("file", Value::String("profile.csv".into())),
                ("length_m", f(1e300)),
            ],
            vec!["terrain.length_m"],
        ),
        (
            "measured/file-blank",
            "measured",
            vec![("file", Value::String("  ".into()))],
            vec!["terrain.file"],
        ),
        (
            "measured/file-missing-key",
            "measured",
            vec![("length_m", f(10.0))],
            vec!["terrain.file", "file"],
        ),
        (
            "sine/wavelength-missing",
            "sine",
            vec![("amplitude_m", f(0.1)), ("waves", Value::Integer(3))],
            vec!["terrain.wavelength_m", "wavelength_m"],
        ),
        (
            "unknown-kind",
            "spiral",
            vec![("length_m", f(10.0))],
            vec!["terrain.kind"],
        ),
        (
            "sine/misspelt-key",
            "sine",
            vec![
                ("wavelength_m", f(4.0)),
                ("amplitude_m", f(0.1)),
                ("waves", Value::Integer(3)),
                ("lead_in_mm", f(1.0)),
            ],
            vec!["did you mean `lead_in_m`?"],
        ),
        (
            "sine/key-of-another-kind",
            "sine",
            vec![
                ("wavelength_m", f(4.0)),
                ("amplitude_m", f(0.1)),
                ("waves", Value::Integer(3)),
                ("depth_m", f(0.1)),
            ],
            vec!["terrain.depth_m"],
        ),
    ];
    for (name, kind, table, keys) in cases {
        let tree = terrain_study(kind, &table);
        out.push(terrain_case(format!("terrain/{name}"), &tree, &keys));
    }
    let mut tree = toml::Table::new();
    set(&mut tree, "terrain.length_m", f(10.0));
    out.push(terrain_case(
        "terrain/kind-missing".into(),
        &tree,
        &["terrain.kind", "kind"],
    ));
}

/// Malformed TOML and files that are not study files.
fn toml_cases(out: &mut Vec<Case>) {
    let n = 100_000;
    let texts: Vec<(&str, Vec<u8>)> = vec![
        ("empty", b"".to_vec()),
        ("only-comment", b"# nothing\n".to_vec()),
        (
            "unclosed-header",
            format!("{HEADER}[vehicle\nsprung_mass_kg = 1\n").into(),
        ),
        (
            "missing-equals",
            format!("{HEADER}[vehicle]\nsprung_mass_kg 4100\n").into(),
        ),
        (
            "missing-value",
            format!("{HEADER}[vehicle]\nsprung_mass_kg =\n").into(),
        ),
        (
            "duplicate-key",
            format!("{HEADER}[vehicle]\nsprung_mass_kg = 1\nsprung_mass_kg = 2\n").into(),
        ),
        (
            "duplicate-table",
            format!("{HEADER}[vehicle]\n[vehicle]\n").into(),
        ),
        ("duplicate-study", format!("{HEADER}{HEADER}").into()),
        ("unterminated-string", "[study]\nname = \"bad\n".into()),
        ("bad-escape", "[study]\nname = \"a\\qb\"\n".into()),
        (
            "bad-number",
            format!("{HEADER}[vehicle]\nsprung_mass_kg = 1..2\n").into(),
        ),
        (
            "leading-zero",
            format!("{HEADER}[vehicle]\nsprung_mass_kg = 0100\n").into(),
        ),
        (
            "integer-overflow",
            format!("{HEADER}[study]\nseed = 99999999999999999999\n").into(),
        ),
        (
            "bare-word",
            format!("{HEADER}[control]\nlaw = passive\n").into(),
        ),
        (
            "not-utf8",
            [HEADER.as_bytes(), b"[vehicle]\n# \xff\xfe\n"].concat(),
        ),
        ("nul-bytes", [HEADER.as_bytes(), b"\0\0\0"].concat()),
        ("binary", (0..=255u8).cycle().take(4096).collect()),
        ("json", b"{\"study\": {\"name\": \"x\"}}".to_vec()),
        ("study-not-a-table", b"study = 3\n".to_vec()),
        ("section-is-value", format!("{HEADER}vehicle = 3\n").into()),
        ("sweep-is-value", format!("{HEADER}sweep = [1]\n").into()),
        (
            "variant-is-table",
            format!("{HEADER}[variant]\nname = \"a\"\n").into(),
        ),
        (
            "deep-arrays",
            format!(
                "{HEADER}[sweep]\n\"control.csky_ns_per_m\" = {}0{}\n",
                "[".repeat(n),
                "]".repeat(n)
            )
            .into(),
        ),
        (
            "deep-inline-tables",
            format!(
                "{HEADER}[sweep]\na = {}0{}\n",
                "{ b = ".repeat(n),
                " }".repeat(n)
            )
            .into(),
        ),
        (
            "deep-dotted-key",
            format!("{HEADER}[sweep]\n{} = 1\n", vec!["a"; n].join(".")).into(),
        ),
        (
            "deep-table-header",
            format!("{HEADER}[{}]\nb = 1\n", vec!["sweep"; n].join(".")).into(),
        ),
        (
            "deep-array-of-tables",
            format!("{HEADER}[[{}]]\nb = 1\n", vec!["variant"; n].join(".")).into(),
        ),
        (
            "long-line",
            format!("{HEADER}[study]\ndescription = \"{}\n", "x".repeat(1 << 20)).into(),
        ),
    ];
    for (name, text) in texts {
        out.push(study_case(format!("toml/{name}"), text, &[]));
    }
    out.push(
        Case::new("toml/study-missing", &["check", "{dir}/study.toml"])
            .names(&["{dir}/study.toml"])
            .exits(&[1, 2]),
    );
    out.push(
        Case::new("toml/study-is-directory", &["check", "{dir}/study.toml"])
            .input("study.toml", Input::Dir)
            .names(&["{dir}/study.toml"])
            .exits(&[1, 2]),
    );
}

/// Bad `[sweep]`, `[[variant]]`, `[sample]` and `[limits]` entries, and studies too big to run.
fn axis_cases(out: &mut Vec<Case>) {
    let terrain = "[terrain]\nkind = \"flat\"\nlength_m = 20.0\n";
    let sweep = |body: &str| format!("{HEADER}{terrain}\n[sweep]\n{body}\n");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("sweep/not-a-list", sweep("\"control.csky_ns_per_m\" = 3"), vec!["control.csky_ns_per_m"]),
        ("sweep/string-not-a-list", sweep("\"control.law\" = \"passive\""), vec!["control.law"]),
        ("sweep/empty-list", sweep("\"control.csky_ns_per_m\" = []"), vec!["control.csky_ns_per_m"]),
        ("sweep/mixed-list", sweep("\"control.csky_ns_per_m\" = [1, \"a\"]"), vec!["control.csky_ns_per_m"]),
        ("sweep/booleans", sweep("\"control.csky_ns_per_m\" = [true, false]"), vec!["control.csky_ns_per_m"]),
        ("sweep/nested-list", sweep("\"control.csky_ns_per_m\" = [[1], [2]]"), vec!["control.csky_ns_per_m"]),
        ("sweep/unknown-path", sweep("\"control.no_such_gain\" = [1, 2]"), vec!["control.no_such_gain"]),
        ("sweep/unknown-section", sweep("\"nope.x\" = [1, 2]"), vec!["nope.x"]),
        ("sweep/misspelt-path", sweep("\"control.csky_ns_per_mm\" = [1, 2]"), vec!["did you mean `control.csky_ns_per_m`?"]),
        ("sweep/misspelt-speed", sweep("speed_kph = [10, 20]"), vec!["did you mean `speed_kmh`?"]),
        ("sweep/path-through-value", sweep("\"vehicle.sprung_mass_kg.x\" = [1]"), vec!["vehicle.sprung_mass_kg.x"]),
        ("sweep/path-to-table", sweep("\"suspension.damper\" = [1]"), vec!["suspension.damper"]),
        ("sweep/empty-path", sweep("\"\" = [1]"), vec!["sweep"]),
        ("sweep/wrong-type", sweep("\"control.law\" = [3, 4]"), vec!["control.law"]),
        ("sweep/unknown-law", sweep("\"control.law\" = [\"passive\", \"psychic\"]"), vec!["control.law"]),
        ("sweep/number-for-string", sweep("\"suspension.spring\" = [1]"), vec!["suspension.spring"]),
        ("sweep/string-for-number", sweep("\"vehicle.sprung_mass_kg\" = [\"heavy\"]"), vec!["vehicle.sprung_mass_kg"]),
        ("sweep/stations-scalar", sweep("\"in_plane.station_positions_m\" = [1.0]"), vec!["in_plane.station_positions_m"]),
        ("sweep/range-no-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-zero-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 0 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-negative-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = -3 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-fraction-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 2.5 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-string-from", sweep("\"control.csky_ns_per_m\" = { from = \"0\", to = 1, steps = 2 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-nan", sweep("\"control.csky_ns_per_m\" = { from = nan, to = 1, steps = 2 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-inf", sweep("\"control.csky_ns_per_m\" = { from = 0, to = inf, steps = 2 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-misspelt-key", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, step = 2 }"), vec!["did you mean `steps`?"]),
        ("sweep/range-extra-key", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 2, by = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sweep/range-huge-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 1_000_000_000_000 }"), vec!["control.csky_ns_per_m", "designs", "max_designs"]),
        ("sweep/range-i64-max-steps", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 9223372036854775807 }"), vec!["control.csky_ns_per_m", "designs", "max_designs"]),
        ("sweep/speed-via-simulation", sweep("\"simulation.speed_kmh\" = [10, 20]"), vec!["simulation.speed_kmh"]),
        ("sweep/speed-negative", sweep("speed_kmh = [10, -20]"), vec!["speed_kmh"]),
        ("sweep/speed-zero", sweep("speed_kmh = [0]"), vec!["speed_kmh"]),
        ("sweep/speed-nan", sweep("speed_kmh = [nan]"), vec!["speed_kmh"]),
        ("sweep/speed-inf", sweep("speed_kmh = [inf]"), vec!["speed_kmh"]),
        ("sweep/speed-string", sweep("speed_kmh = [\"fast\"]"), vec!["speed_kmh"]),
        ("sweep/speed-empty", sweep("speed_kmh = []"), vec!["speed_kmh"]),
        ("sweep/terrain-out-of-range", sweep("\"terrain.length_m\" = [10, -1]"), vec!["terrain.length_m"]),
        ("sweep/terrain-nan", sweep("\"terrain.length_m\" = [nan]"), vec!["terrain.length_m"]),
        ("sweep/terrain-unknown-kind", sweep("\"terrain.kind\" = [\"flat\", \"spiral\"]"), vec!["terrain.kind"]),
        ("sweep/terrain-key-of-another-kind", sweep("\"terrain.waves\" = [1, 2]"), vec!["terrain.waves"]),
        ("sweep/terrain-huge", sweep("\"terrain.realisation\" = { from = 0, to = 1, steps = 4_000_000_000 }"), vec!["terrain.realisation", "terrain cases", "max_terrains"]),
        ("sweep/runs-over-limit", sweep("\"control.csky_ns_per_m\" = { from = 0, to = 1, steps = 100_000 }\n\"control.cground_ns_per_m\" = { from = 0, to = 1, steps = 100_000 }"), vec!["designs", "max_designs", "runs", "max_runs"]),
        ("sweep/set-by-variant-too", format!("{HEADER}{terrain}\n[[variant]]\nname = \"a\"\n\"control.csky_ns_per_m\" = 1.0\n\n[sweep]\n\"control.csky_ns_per_m\" = [1, 2]\n"), vec!["control.csky_ns_per_m"]),
        ("sweep/in-plane-track-length", format!("[study]\nname = \"x\"\nmodel = \"in-plane\"\n\n{terrain}\n[sweep]\n\"in_plane.track_contact_length_m\" = [0.1, 0.2]\n"), vec!["in_plane.track_contact_length_m"]),
    ];
    let variant = |body: &str| format!("{HEADER}{terrain}\n[[variant]]\n{body}\n");
    let mut cases = cases;
    cases.extend(vec![
        ("variant/name-missing", variant("\"control.law\" = \"passive\""), vec!["variant[0].name"]),
        ("variant/name-number", variant("name = 3"), vec!["variant[0].name"]),
        ("variant/name-duplicate", format!("{HEADER}{terrain}\n[[variant]]\nname = \"a\"\n[[variant]]\nname = \"a\"\n"), vec!["variant[1].name"]),
        ("variant/terrain-key", variant("name = \"a\"\n\"terrain.length_m\" = 5.0"), vec!["terrain.length_m"]),
        ("variant/speed", variant("name = \"a\"\nspeed_kmh = 5.0"), vec!["speed_kmh"]),
        ("variant/unknown-path", variant("name = \"a\"\n\"control.nope\" = 1"), vec!["control.nope"]),
        ("variant/path-in-another-table", variant("name = \"a\"\n\"suspension.csky_ns_per_m\" = 1"), vec!["did you mean `control.csky_ns_per_m`?"]),
        ("variant/wrong-type", variant("name = \"a\"\n\"control.law\" = 1"), vec!["control.law"]),
        ("variant/unknown-law", variant("name = \"a\"\n\"control.law\" = \"psychic\""), vec!["control.law"]),
        ("variant/table-value", variant("name = \"a\"\n\"control.pid\" = 1"), vec!["control.pid"]),
        ("variant/array-for-number", variant("name = \"a\"\n\"control.csky_ns_per_m\" = [1, 2]"), vec!["control.csky_ns_per_m"]),
        ("variant/in-plane-track-length", format!("[study]\nname = \"x\"\nmodel = \"in-plane\"\n\n{terrain}\n[[variant]]\nname = \"a\"\n\"in_plane.track_contact_length_m\" = 0.1\n"), vec!["in_plane.track_contact_length_m"]),
        ("sample/in-plane-track-length", format!("[study]\nname = \"x\"\nmodel = \"in-plane\"\n\n{terrain}\n[sample]\nmethod = \"random\"\ncount = 4\n[sample.factors]\n\"in_plane.track_contact_length_m\" = {{ distribution = \"uniform\", min = 0.1, max = 0.2 }}\n"), vec!["in_plane.track_contact_length_m"]),
    ]);
    let sample = |body: &str| format!("{HEADER}{terrain}\n[sample]\n{body}\n");
    let uniform = "[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 0, max = 1 }";
    cases.extend(vec![
        ("sample/method-missing", sample(&format!("count = 4\n{uniform}")), vec!["sample.method"]),
        ("sample/method-unknown", sample(&format!("method = \"magic\"\ncount = 4\n{uniform}")), vec!["sample.method"]),
        ("sample/method-number", sample(&format!("method = 1\ncount = 4\n{uniform}")), vec!["sample.method"]),
        ("sample/count-missing", sample(&format!("method = \"lhs\"\n{uniform}")), vec!["sample.count"]),
        ("sample/count-zero", sample(&format!("method = \"lhs\"\ncount = 0\n{uniform}")), vec!["sample.count"]),
        ("sample/count-negative", sample(&format!("method = \"random\"\ncount = -4\n{uniform}")), vec!["sample.count"]),
        ("sample/count-fraction", sample(&format!("method = \"random\"\ncount = 4.5\n{uniform}")), vec!["sample.count"]),
        ("sample/count-string", sample(&format!("method = \"random\"\ncount = \"4\"\n{uniform}")), vec!["sample.count"]),
        ("sample/count-over-points", sample(&format!("method = \"sobol\"\ncount = 8_589_934_592\n{uniform}")), vec!["sample.count"]),
        ("sample/count-huge", sample(&format!("method = \"sobol\"\ncount = 4_294_967_296\n{uniform}")), vec!["sample.count", "designs", "max_designs"]),
        ("sample/levels-with-lhs", sample(&format!("method = \"lhs\"\ncount = 4\nlevels = 3\n{uniform}")), vec!["sample.levels"]),
        ("sample/count-with-grid", sample(&format!("method = \"grid\"\ncount = 4\n{uniform}")), vec!["sample.count"]),
        ("sample/grid-no-levels", sample(&format!("method = \"grid\"\n{uniform}")), vec!["sample.levels"]),
        ("sample/grid-too-big", sample("method = \"grid\"\nlevels = 1_000_000\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 0, max = 1 }\n\"control.cground_ns_per_m\" = { distribution = \"uniform\", min = 0, max = 1 }"), vec!["sample.levels", "designs", "max_designs"]),
        ("sample/saltelli-count-one", sample(&format!("method = \"saltelli\"\ncount = 1\n{uniform}")), vec!["sample.count"]),
        ("sample/saltelli-levels", sample(&format!("method = \"saltelli\"\ncount = 8\nlevels = 4\n{uniform}")), vec!["sample.levels"]),
        ("sample/saltelli-second-order-text", sample(&format!("method = \"saltelli\"\ncount = 8\nsecond_order = \"yes\"\n{uniform}")), vec!["sample.second_order"]),
        ("sample/saltelli-second-order-one-factor", sample(&format!("method = \"saltelli\"\ncount = 8\nsecond_order = true\n{uniform}")), vec!["sample.second_order"]),
        ("sample/saltelli-too-many-points", sample(&format!("method = \"saltelli\"\ncount = 2_000_000_000\n{uniform}")), vec!["sample.count"]),
        ("sample/morris-no-trajectories", sample(&format!("method = \"morris\"\nlevels = 4\n{uniform}")), vec!["sample.trajectories"]),
        ("sample/morris-odd-levels", sample(&format!("method = \"morris\"\ntrajectories = 4\nlevels = 5\n{uniform}")), vec!["sample.levels"]),
        ("sample/morris-count", sample(&format!("method = \"morris\"\ntrajectories = 4\ncount = 5\n{uniform}")), vec!["sample.count"]),
        ("sample/morris-unbounded-normal", sample("method = \"morris\"\ntrajectories = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"normal\", mean = 1000, std = 10 }"), vec!["control.csky_ns_per_m"]),
        ("sample/trajectories-with-lhs", sample(&format!("method = \"lhs\"\ncount = 4\ntrajectories = 3\n{uniform}")), vec!["sample.trajectories"]),
        ("sample/factors-missing", sample("method = \"lhs\"\ncount = 4"), vec!["sample.factors"]),
        ("sample/factors-empty", sample("method = \"lhs\"\ncount = 4\n[sample.factors]"), vec!["sample.factors"]),
        ("sample/misspelt-key", sample(&format!("method = \"lhs\"\ncount = 4\nlevles = 3\n{uniform}")), vec!["did you mean `levels`?"]),
        ("sample/unknown-key", sample(&format!("method = \"lhs\"\ncount = 4\nseed = 3\n{uniform}")), vec!["sample.seed"]),
        ("sample/factor-not-a-table", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = 3"), vec!["control.csky_ns_per_m"]),
        ("sample/distribution-missing", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { min = 0, max = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/distribution-unknown", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"cauchy\", min = 0, max = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/uniform-max-below-min", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 1, max = 0 }"), vec!["control.csky_ns_per_m"]),
        ("sample/uniform-nan", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = nan, max = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/uniform-inf", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 0, max = inf }"), vec!["control.csky_ns_per_m"]),
        ("sample/uniform-string", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = \"0\", max = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/uniform-extra-key", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 0, max = 1, mean = 3 }"), vec!["control.csky_ns_per_m"]),
        ("sample/log-uniform-negative", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"log_uniform\", min = -1, max = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/normal-std-negative", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"normal\", mean = 1, std = -1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/normal-std-missing", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"normal\", mean = 1 }"), vec!["control.csky_ns_per_m"]),
        ("sample/choice-empty", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.law\" = { distribution = \"choice\", values = [] }"), vec!["control.law"]),
        ("sample/choice-mixed", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.law\" = { distribution = \"choice\", values = [\"passive\", 1] }"), vec!["control.law"]),
        ("sample/choice-wrong-type", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.law\" = { distribution = \"choice\", values = [1, 2] }"), vec!["control.law"]),
        ("sample/misspelt-table", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"supension.precharge_pa\" = { distribution = \"uniform\", min = 6e6, max = 7e6 }"), vec!["did you mean `suspension.precharge_pa`?"]),
        ("sample/distribution-misspelt-key", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.csky_ns_per_m\" = { distribution = \"uniform\", min = 0, maxx = 1 }"), vec!["did you mean `max`?"]),
        ("sample/unknown-path", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"control.nope\" = { distribution = \"uniform\", min = 0, max = 1 }"), vec!["control.nope"]),
        ("sample/terrain-factor", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\n\"terrain.length_m\" = { distribution = \"uniform\", min = 10, max = 20 }"), vec!["terrain.length_m"]),
        ("sample/speed-factor", sample("method = \"lhs\"\ncount = 4\n[sample.factors]\nspeed_kmh = { distribution = \"uniform\", min = 10, max = 20 }"), vec!["speed_kmh"]),
        ("sample/also-swept", format!("{HEADER}{terrain}\n[sweep]\n\"control.csky_ns_per_m\" = [1, 2]\n\n[sample]\nmethod = \"lhs\"\ncount = 4\n{uniform}\n"), vec!["control.csky_ns_per_m"]),
        ("sample/too-many-factors", sample(&format!("method = \"random\"\ncount = 4\n[sample.factors]\n{}", (0..101).map(|i| format!("\"f{i}\" = {{ distribution = \"uniform\", min = 0, max = 1 }}")).collect::<Vec<_>>().join("\n"))), vec!["sample.factors"]),
    ]);
    // Studies too big to run: every one must be refused before it allocates or runs.
    let sim = |body: &str| format!("{HEADER}{terrain}\n[simulation]\n{body}\n");
    let big = |kind: &str, body: &str| format!("{HEADER}[terrain]\nkind = \"{kind}\"\n{body}\n");
    cases.extend(vec![
        ("size/duration-huge", sim("duration_s = 1e300"), vec![]),
        ("size/duration-a-year", sim("duration_s = 3.2e7"), vec![]),
        ("size/step-tiny", sim("dt_s = 1e-12"), vec![]),
        ("size/speed-tiny", sim("speed_kmh = 1e-300"), vec![]),
        ("size/spacing-tiny", sim("terrain_spacing_m = 1e-12"), vec![]),
        ("size/flat-huge", big("flat", "length_m = 1e300"), vec![]),
        ("size/flat-long", big("flat", "length_m = 1e9"), vec![]),
        ("size/sine-many-waves", big("sine", "wavelength_m = 4.0\namplitude_m = 0.1\nwaves = 4294967295"), vec![]),
        ("size/sine-huge-wavelength", big("sine", "wavelength_m = 1e300\namplitude_m = 0.1\nwaves = 1"), vec![]),
        ("size/lead-in-huge", big("step", "height_m = 0.1\nlead_in_m = 1e300"), vec![]),
        ("size/lead-out-huge", big("pothole", "length_m = 1.0\ndepth_m = 0.1\nlead_out_m = 1e300"), vec![]),
        ("size/iso8608-huge", big("iso8608", "class = \"C\"\nlength_m = 1e300"), vec![]),
        ("size/iso8608-long", big("iso8608", "class = \"C\"\nlength_m = 1e10"), vec![]),
        ("size/rms-elevation-huge", big("rms-elevation", "rms_m = 0.02\nlength_m = 1e300"), vec![]),
        ("size/trapezoid-huge", big("trapezoid", "ramp_m = 1e300\ntop_m = 1.0\nheight_m = 0.1"), vec![]),
        ("size/half-sine-huge", big("half-sine-bump", "length_m = 1e300\nheight_m = 0.1"), vec![]),
        ("size/speeds-many", sweep("speed_kmh = { from = 1, to = 100, steps = 1_000_000_000 }"), vec![]),
        ("limits/zero", format!("{HEADER}{terrain}\n[limits]\nmax_runs = 0\n"), vec!["max_runs"]),
        ("limits/negative", format!("{HEADER}{terrain}\n[limits]\nmax_runs = -1\n"), vec!["max_runs"]),
        ("limits/string", format!("{HEADER}{terrain}\n[limits]\nmax_designs = \"many\"\n"), vec!["max_designs"]),
        ("limits/unknown-key", format!("{HEADER}{terrain}\n[limits]\nmax_patience = 3\n"), vec!["max_patience"]),
        ("limits/steps-per-run-over-engine", format!("{HEADER}{terrain}\n[limits]\nmax_steps_per_run = 18446744073709551615\n"), vec!["max_steps_per_run"]),
        ("limits/terrain-samples-over-engine", format!("{HEADER}{terrain}\n[limits]\nmax_terrain_samples = 2147483648\n"), vec!["max_terrain_samples"]),
        ("limits/exceeded", format!("{HEADER}{terrain}\n[limits]\nmax_runs = 3\n\n[sweep]\nspeed_kmh = [10, 20, 30, 40]\n"), vec!["max_runs"]),
        ("exposure/unknown-key", format!("{HEADER}{terrain}\n[exposure]\nband = true\n"), vec!["exposure.band"]),
        ("exposure/bands-string", format!("{HEADER}{terrain}\n[exposure]\nbands = \"yes\"\n"), vec!["exposure.bands"]),
        ("exposure/boundaries-number", format!("{HEADER}{terrain}\n[exposure]\nboundaries = 3\n"), vec!["exposure.boundaries"]),
        ("exposure/boundaries-empty", format!("{HEADER}{terrain}\n[exposure]\nboundaries = \" \"\n"), vec!["exposure.boundaries"]),
        ("exposure/bands-off-with-boundaries", format!("{HEADER}{terrain}\n[exposure]\nbands = false\nboundaries = \"b.csv\"\n"), vec!["exposure.bands"]),
        ("exposure/boundaries-missing", format!("{HEADER}{terrain}\n[exposure]\nboundaries = \"no-such-table.csv\"\n"), vec!["exposure.boundaries", "no-such-table.csv"]),
        ("exposure/boundaries-directory", format!("{HEADER}{terrain}\n[exposure]\nboundaries = \".\"\n"), vec!["exposure.boundaries"]),
        ("exposure/swept", format!("{HEADER}{terrain}\n[sweep]\n\"exposure.bands\" = [true, false]\n"), vec!["exposure.bands"]),
        ("exposure/bands-step-too-long", format!("{HEADER}[simulation]\ndt_s = 0.006\n{terrain}\n[exposure]\nbands = true\n"), vec!["simulation.dt_s"]),
    ]);
    for (i, (name, text, keys)) in cases.into_iter().enumerate() {
        let c = study_case(name, text, &keys);
        if i.is_multiple_of(4) || name.starts_with("size/") {
            out.push(as_run(&c));
        }
        out.push(c);
    }
}

/// Measured profiles that are not profiles.
fn profile_cases(out: &mut Vec<Case>) {
    let study = |file: &str, extra: &str| {
        format!("{HEADER}[terrain]\nkind = \"measured\"\nfile = \"{file}\"\n{extra}\n")
    };
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("empty", b"".to_vec()),
        ("header-only", b"x_m,z_m\n".to_vec()),
        ("no-header", b"0,0\n1,0.1\n2,0\n".to_vec()),
        ("header-without-z", b"x_m,y_m\n0,0\n1,0.1\n".to_vec()),
        ("one-sample", b"x_m,z_m\n0,0\n".to_vec()),
        ("garbage-line", b"x_m,z_m\n0,0\n1,zero\n2,0\n".to_vec()),
        ("missing-column", b"x_m,z_m\n0,0\n1\n2,0\n".to_vec()),
        ("extra-columns", b"x_m,z_m\n0,0,5\n1,0.1,5\n".to_vec()),
        (
            "non-increasing-x",
            b"x_m,z_m\n0,0\n2,0.1\n1,0\n3,0\n".to_vec(),
        ),
        ("repeated-x", b"x_m,z_m\n0,0\n1,0.1\n1,0.2\n2,0\n".to_vec()),
        ("nan-z", b"x_m,z_m\n0,0\n1,nan\n2,0\n".to_vec()),
        ("nan-x", b"x_m,z_m\n0,0\nNaN,0.1\n2,0\n".to_vec()),
        ("inf-z", b"x_m,z_m\n0,0\n1,inf\n2,0\n".to_vec()),
        ("huge-x", b"x_m,z_m\n0,0\n1e400,0.1\n".to_vec()),
        ("not-utf8", b"x_m,z_m\n0,0\n1,\xff\n".to_vec()),
        ("binary", (0..=255u8).cycle().take(4096).collect()),
        ("fake-arrow", [b"ARROW1".as_slice(), &[0u8; 64]].concat()),
        ("arrow-header-only", b"ARROW1\0\0".to_vec()),
    ];
    // `check` of a study whose profile is bad: the error names the profile, the file at fault.
    let case = |name: &str, text: String, profile: &str| {
        Case::new(format!("profile/{name}"), &["check", "{dir}/study.toml"])
            .file("study.toml", text)
            .names(&[&format!("{{dir}}/{profile}")])
    };
    for (name, bytes) in files {
        out.push(case(name, study("profile.csv", ""), "profile.csv").file("profile.csv", bytes));
    }
    out.push(
        case(
            "text-named-arrow",
            study("profile.arrow", ""),
            "profile.arrow",
        )
        .file("profile.arrow", b"x_m,z_m\nthis is not arrow\n".to_vec()),
    );
    out.push(
        case(
            "too-short",
            study("profile.csv", "length_m = 500.0"),
            "profile.csv",
        )
        .file("profile.csv", profile_csv())
        .names(&["terrain.length_m"]),
    );
    out.push(case("missing", study("missing.csv", ""), "missing.csv").exits(&[1, 2]));
    out.push(
        case("directory", study("profile.csv", ""), "profile.csv")
            .input("profile.csv", Input::Dir)
            .exits(&[1, 2]),
    );
    out.push(case("is-the-study", study("study.toml", ""), "study.toml"));
    let runs: Vec<Case> = out
        .iter()
        .filter(|c| c.name.starts_with("profile/"))
        .step_by(3)
        .map(as_run)
        .collect();
    out.extend(runs);
}

/// The text of a parameter value as a CSV cell; `None` for what a cell cannot hold (a list,
/// an empty name) or holds as another kind (a string that reads as a number).
fn csv_cell(v: &Value) -> Option<String> {
    match v {
        Value::Float(x) => Some(if x.is_nan() {
            "NaN".into()
        } else {
            format!("{x:e}")
        }),
        Value::Integer(i) => Some(i.to_string()),
        Value::Boolean(b) => Some(b.to_string()),
        Value::String(s) if s.is_empty() || s.parse::<f64>().is_ok() || s.contains(',') => None,
        Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

/// Design points (`check --points`, and a few through `run`): every parameter with every bad
/// value of its class as a points cell (after a row of its default), and bad points files.
/// Each error names the points file and the parameter.
fn points_cases(out: &mut Vec<Case>) {
    let base = defaults();
    let mut keys = Vec::new();
    leaves(&base, "", &mut keys);
    let case = |name: String, csv: String| {
        Case::new(
            format!("points/{name}"),
            &["check", "{dir}/study.toml", "--points", "{dir}/p.csv"],
        )
        .file("study.toml", HEADER)
        .file("p.csv", csv)
        .names(&["{dir}/p.csv"])
    };
    let mut n = 0usize;
    for (key, default) in keys.iter().filter(|(k, _)| !k.starts_with("terrain.")) {
        let (range, extra) = classify(key).expect("classified by key_cases");
        let Some(first) = csv_cell(default) else {
            continue;
        };
        let mut names = vec![key.as_str()];
        names.extend(extra.iter().flat_map(|(_, n)| n.iter().copied()));
        for (label, v) in bad_values(range) {
            let Some(cell) = csv_cell(&v) else {
                continue;
            };
            let c = case(
                format!("{key}/{label}"),
                format!("{key}\n{first}\n{cell}\n"),
            )
            .names(&names);
            if n.is_multiple_of(7) {
                let mut r = c.clone();
                r.name = format!("{}/run", c.name);
                r.args = [
                    "run",
                    "{dir}/study.toml",
                    "--points",
                    "{dir}/p.csv",
                    "-o",
                    "{dir}/out.arrow",
                    "--backend",
                    "cpu",
                    "-q",
                ]
                .map(String::from)
                .to_vec();
                out.push(r);
            }
            n += 1;
            out.push(c);
        }
    }
    let csky = "control.csky_ns_per_m";
    for (name, csv, key) in [
        ("unknown-column", format!("{csky}x\n1\n"), "csky_ns_per_mx"),
        (
            "near-column",
            format!("{csky}x\n1\n"),
            "did you mean `control.csky_ns_per_m`?",
        ),
        ("column-twice", format!("{csky},{csky}\n1,2\n"), csky),
        ("header-only", format!("{csky}\n"), "at least one row"),
        ("empty", String::new(), "p.csv"),
        (
            "ragged",
            format!("{csky},control.law\n1,passive\n2\n"),
            "row",
        ),
        ("empty-cell", format!("{csky}\n1\n\"\"\n"), "empty"),
        ("mixed-kinds", format!("{csky}\n1\npassive\n"), csky),
        (
            "not-utf8",
            format!("{csky}\n1\n\u{fffd}\n").replace('\u{fffd}', "\u{ff}"),
            "p.csv",
        ),
        (
            "terrain",
            "terrain.amplitude_m\n0.1\n".into(),
            "terrain.amplitude_m",
        ),
        ("speed", "speed_kmh\n10\n".into(), "speed_kmh"),
        (
            "study-speed",
            "simulation.speed_kmh\n10\n".into(),
            "simulation.speed_kmh",
        ),
        (
            "study-spacing",
            "simulation.terrain_spacing_m\n0.05\n".into(),
            "simulation.terrain_spacing_m",
        ),
        (
            "long-name",
            format!("{csky},control.law\n1,{}\n", "x".repeat(300)),
            "at most 256 bytes",
        ),
        (
            "long-column",
            format!("{}\n1\n", "y".repeat(300)),
            "at most 256 bytes",
        ),
        (
            "many-columns",
            (0..101)
                .map(|i| format!("c{i}"))
                .collect::<Vec<_>>()
                .join(",")
                + "\n",
            "at most 100 columns",
        ),
    ] {
        out.push(case(name.into(), csv).names(&[key]));
    }
    out.push(case("not-utf8-bytes".into(), String::new()).file(
        "p.csv",
        [format!("{csky}\n1\n").as_bytes(), b"\xff\xfe\n"].concat(),
    ));
    // Files of other names and kinds.
    for (name, file, bytes) in [
        (
            "fake-parquet",
            "p.parquet",
            b"PAR1 not a parquet file".to_vec(),
        ),
        (
            "fake-arrow",
            "p.arrow",
            [b"ARROW1".as_slice(), &[0u8; 64]].concat(),
        ),
        (
            "text-named-arrow",
            "p.feather",
            b"control.csky_ns_per_m\n1\n".to_vec(),
        ),
        (
            "unknown-extension",
            "p.txt",
            b"control.csky_ns_per_m\n1\n".to_vec(),
        ),
    ] {
        out.push(
            Case::new(
                format!("points/{name}"),
                &[
                    "check",
                    "{dir}/study.toml",
                    "--points",
                    &format!("{{dir}}/{file}"),
                ],
            )
            .file("study.toml", HEADER)
            .file(file, bytes)
            .names(&[&format!("{{dir}}/{file}")]),
        );
    }
    out.push(
        Case::new(
            "points/missing",
            &["check", "{dir}/study.toml", "--points", "{dir}/none.csv"],
        )
        .file("study.toml", HEADER)
        .names(&["{dir}/none.csv"]),
    );
    out.push(
        case("directory".into(), String::new())
            .input("dir.csv", Input::Dir)
            .exits(&[1, 2]),
    );
    if let Some(c) = out.last_mut() {
        c.args[3] = "{dir}/dir.csv".into();
        c.names = vec![vec!["{dir}/dir.csv".into()]];
    }
    // The points and the study's own axes, sizes and tables.
    let study_case = |name: &str, text: String, key: &str| {
        case(name.into(), format!("{csky}\n1000\n2000\n3000\n"))
            .file("study.toml", format!("{HEADER}{text}"))
            .names(&[key])
    };
    out.push(study_case(
        "also-swept",
        format!("[sweep]\n\"{csky}\" = [1, 2]\n"),
        csky,
    ));
    out.push(study_case(
        "also-a-variant",
        format!("[[variant]]\nname = \"a\"\n\"{csky}\" = 1\n"),
        csky,
    ));
    for (name, text) in [
        (
            "spacing-swept",
            "[sweep]\n\"simulation.terrain_spacing_m\" = [0.02, 0.04]\n",
        ),
        (
            "spacing-in-a-variant",
            "[[variant]]\nname = \"a\"\n\"simulation.terrain_spacing_m\" = 0.04\n",
        ),
        (
            "speed-in-a-variant",
            "[[variant]]\nname = \"a\"\n\"simulation.speed_kmh\" = 40\n",
        ),
    ] {
        out.push(
            Case::new(format!("points/{name}"), &["check", "{dir}/study.toml"])
                .file("study.toml", format!("{HEADER}{text}"))
                .names(&["{dir}/study.toml"])
                .names(&["simulation."]),
        );
    }
    out.push(study_case(
        "over-max-designs",
        "[limits]\nmax_designs = 2\n".into(),
        "max_designs",
    ));
    // A study with design points of its own refuses `--points`: the study is named.
    let own = |c: Case| Case {
        names: vec![vec!["{dir}/study.toml".into()], c.names[1].clone()],
        ..c
    };
    out.push(own(study_case(
        "and-a-sample",
        "[sample]\nmethod = \"random\"\ncount = 4\n[sample.factors]\n\"control.kp\" = { distribution = \"uniform\", min = 1, max = 2 }\n".into(),
        "[sample]",
    )));
    out.push(own(study_case(
        "and-points-in-the-study",
        "[points]\nfile = \"p.csv\"\n".into(),
        "[points]",
    )));
    for (name, table, key) in [
        ("points-and-sample", "[points]\nfile = \"p.csv\"\n[sample]\nmethod = \"random\"\ncount = 4\n[sample.factors]\n\"control.kp\" = { distribution = \"uniform\", min = 1, max = 2 }\n", "points"),
        ("points-unknown-key", "[points]\nfile = \"p.csv\"\nformat = \"csv\"\n", "points.format"),
        ("points-file-number", "[points]\nfile = 3\n", "points.file"),
        ("points-file-missing", "[points]\nfile = \"none.csv\"\n", "none.csv"),
    ] {
        out.push(
            Case::new(format!("points/{name}"), &["check", "{dir}/study.toml"])
                .file("study.toml", format!("{HEADER}{table}"))
                .file("p.csv", format!("{csky}\n1\n"))
                .names(&["{dir}/"])
                .names(&[key]),
        );
    }
}

/// A small result file of the analysis commands, written once.
fn results_file() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let study = dir.path().join("study.toml");
        std::fs::write(
            &study,
            format!(
                "{HEADER}[control]\nlaw = \"skyhook-on-off\"\n\n[terrain]\nkind = \"half-sine-bump\"\nlength_m = 1.0\nheight_m = 0.05\nlead_in_m = 2.0\nlead_out_m = 3.0\n\n[sweep]\n\"control.csky_ns_per_m\" = [0, 15000, 30000]\nspeed_kmh = [20, 40]\n"
            ),
        )
        .unwrap();
        let out = dir.path().join("results.arrow");
        let o = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
            .args(["run", study.to_str().unwrap(), "-o", out.to_str().unwrap(), "--backend", "cpu", "-q"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(out).unwrap()
    })
}

/// An Arrow IPC file that is not a result file: one column `foo`.
fn foreign_arrow() -> Vec<u8> {
    use arrow::array::Float64Array;
    use arrow::datatypes::{DataType, Field, Schema};
    let schema = std::sync::Arc::new(Schema::new(vec![Field::new(
        "foo",
        DataType::Float64,
        false,
    )]));
    let batch = arrow::record_batch::RecordBatch::try_new(
        schema.clone(),
        vec![std::sync::Arc::new(Float64Array::from(vec![1.0, 2.0]))],
    )
    .unwrap();
    let mut bytes = Vec::new();
    let mut w = arrow::ipc::writer::FileWriter::try_new(&mut bytes, &schema).unwrap();
    w.write(&batch).unwrap();
    w.finish().unwrap();
    drop(w);
    bytes
}

/// Bad result files and arguments for `pareto`, `summarize`, `plot sweep` and `report`.
fn analysis_cases(out: &mut Vec<Case>) {
    let commands: Vec<(&str, Vec<&str>)> = vec![
        (
            "pareto",
            vec![
                "pareto",
                "{input}",
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "-o",
                "{dir}/front.arrow",
                "--plot",
                "{dir}/front.svg",
            ],
        ),
        (
            "summarize",
            vec!["summarize", "{input}", "-o", "{dir}/summary.arrow"],
        ),
        (
            "plot-sweep",
            vec![
                "plot",
                "sweep",
                "{input}",
                "--x",
                "control.csky_ns_per_m",
                "--y",
                "accel_rms_mps2",
                "-o",
                "{dir}/sweep.svg",
            ],
        ),
        (
            "report",
            vec!["report", "{input}", "-o", "{dir}/report.html"],
        ),
    ];
    let results = results_file().to_vec();
    let half = results[..results.len() / 2].to_vec();
    let inputs: Vec<(&str, &str, Option<Input>, &[i32])> = vec![
        ("missing", "results.arrow", None, &[1, 2]),
        ("empty", "results.arrow", Some(Input::File(vec![])), &[2]),
        (
            "text-named-arrow",
            "results.arrow",
            Some(Input::File(b"run_id,status\n0,ok\n".to_vec())),
            &[2],
        ),
        (
            "study-named-arrow",
            "results.arrow",
            Some(Input::File(HEADER.as_bytes().to_vec())),
            &[2],
        ),
        (
            "binary",
            "results.arrow",
            Some(Input::File((0..=255u8).cycle().take(4096).collect())),
            &[2],
        ),
        ("truncated", "results.arrow", Some(Input::File(half)), &[2]),
        (
            "foreign-arrow",
            "results.arrow",
            Some(Input::File(foreign_arrow())),
            &[2],
        ),
        (
            "text-named-parquet",
            "results.parquet",
            Some(Input::File(b"PAR1 not really".to_vec())),
            &[2],
        ),
        ("empty-directory", "results", Some(Input::Dir), &[1, 2]),
    ];
    for (cmd, args) in &commands {
        for (what, file, input, exits) in &inputs {
            let input_path = format!("{{dir}}/{file}");
            let args: Vec<String> = args
                .iter()
                .map(|a| a.replace("{input}", &input_path))
                .collect();
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let mut c = Case::new(format!("analysis/{cmd}/{what}"), &args)
                .names(&[&input_path])
                .exits(exits);
            if let Some(i) = input {
                c = c.input(file, i.clone());
            }
            out.push(c);
        }
        // A directory holding a file that is not a part of a dataset.
        let input_path = "{dir}/results".to_string();
        let args: Vec<String> = args
            .iter()
            .map(|a| a.replace("{input}", &input_path))
            .collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        out.push(
            Case::new(format!("analysis/{cmd}/directory-of-garbage"), &args)
                .input("results", Input::Dir)
                .file("results/part-00000.arrow", b"garbage".to_vec())
                .names(&["{dir}/results"]),
        );
    }
    // Good results, bad arguments.
    let r = "{dir}/results.arrow";
    let deep_parens = format!(
        "{}status == \"ok\"{}",
        "(".repeat(30_000),
        ")".repeat(30_000)
    );
    let deep_nots = format!("{}status == \"ok\"", "not ".repeat(25_000));
    let long_or = vec!["speed_kmh == 20"; 6000].join(" or ");
    let wheres: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "deep-parentheses",
            deep_parens,
            vec!["--where", "30000", "64"],
        ),
        ("deep-nots", deep_nots, vec!["--where", "25000", "64"]),
        ("long", long_or, vec!["--where", "characters"]),
        ("unknown-column", "nope == 1".into(), vec!["nope"]),
        ("text-against-number", "status > 3".into(), vec!["status"]),
        ("syntax", "speed_kmh = 20".into(), vec!["--where"]),
        ("unclosed", "(speed_kmh == 20".into(), vec!["--where"]),
        ("empty", "".into(), vec!["--where"]),
    ];
    for (what, expr, names) in wheres {
        for (cmd, args) in [
            (
                "pareto",
                vec![
                    "pareto",
                    r,
                    "--minimize",
                    "accel_rms_mps2",
                    "--minimize",
                    "sws_range_m",
                    "-o",
                    "{dir}/front.arrow",
                    "--where",
                    &expr,
                ],
            ),
            (
                "plot-sweep",
                vec![
                    "plot",
                    "sweep",
                    r,
                    "--x",
                    "control.csky_ns_per_m",
                    "--y",
                    "accel_rms_mps2",
                    "-o",
                    "{dir}/sweep.svg",
                    "--where",
                    &expr,
                ],
            ),
        ] {
            let mut c = Case::new(format!("analysis/{cmd}/where-{what}"), &args)
                .file("results.arrow", results.clone());
            for n in &names {
                c = c.names(&[n]);
            }
            out.push(c);
        }
    }
    let columns: Vec<(&str, Vec<&str>, &str)> = vec![
        (
            "pareto/minimize-unknown",
            vec![
                "pareto",
                r,
                "--minimize",
                "nope",
                "--minimize",
                "sws_range_m",
                "-o",
                "{dir}/front.arrow",
            ],
            "nope",
        ),
        (
            "pareto/minimize-text",
            vec![
                "pareto",
                r,
                "--minimize",
                "status",
                "--minimize",
                "sws_range_m",
                "-o",
                "{dir}/front.arrow",
            ],
            "status",
        ),
        (
            "pareto/by-unknown",
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "--by",
                "nope",
                "-o",
                "{dir}/front.arrow",
            ],
            "nope",
        ),
        (
            "pareto/by-misspelt",
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "--by",
                "desing_id",
                "-o",
                "{dir}/front.arrow",
            ],
            "did you mean `design_id`?",
        ),
        (
            "pareto/no-objective",
            vec!["pareto", r, "-o", "{dir}/front.arrow"],
            "minimize",
        ),
        (
            "pareto/reference-count",
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "--reference",
                "1",
                "-o",
                "{dir}/front.arrow",
            ],
            "--reference",
        ),
        (
            "pareto/reference-nan",
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "--reference",
                "nan,1",
                "-o",
                "{dir}/front.arrow",
            ],
            "--reference",
        ),
        (
            "pareto/plot-three",
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--minimize",
                "sws_range_m",
                "--minimize",
                "speed_kmh",
                "-o",
                "{dir}/front.arrow",
                "--plot",
                "{dir}/front.svg",
            ],
            "--plot",
        ),
        (
            "summarize/by-unknown",
            vec!["summarize", r, "--by", "nope", "-o", "{dir}/summary.arrow"],
            "nope",
        ),
        (
            "summarize/metric-unknown",
            vec![
                "summarize",
                r,
                "--metrics",
                "nope",
                "-o",
                "{dir}/summary.arrow",
            ],
            "nope",
        ),
        (
            "plot-sweep/x-unknown",
            vec![
                "plot",
                "sweep",
                r,
                "--x",
                "nope",
                "--y",
                "accel_rms_mps2",
                "-o",
                "{dir}/sweep.svg",
            ],
            "nope",
        ),
        (
            "plot-sweep/y-text",
            vec![
                "plot",
                "sweep",
                r,
                "--x",
                "control.csky_ns_per_m",
                "--y",
                "status",
                "-o",
                "{dir}/sweep.svg",
            ],
            "status",
        ),
        (
            "plot-sweep/by-unknown",
            vec![
                "plot",
                "sweep",
                r,
                "--x",
                "control.csky_ns_per_m",
                "--y",
                "accel_rms_mps2",
                "--by",
                "nope",
                "-o",
                "{dir}/sweep.svg",
            ],
            "nope",
        ),
    ];
    for (name, args, names) in columns {
        out.push(
            Case::new(format!("analysis/{name}"), &args)
                .file("results.arrow", results.clone())
                .names(&[names]),
        );
    }
}

fn corpus() -> Vec<Case> {
    let mut out = Vec::new();
    key_cases(&mut out);
    terrain_cases(&mut out);
    toml_cases(&mut out);
    axis_cases(&mut out);
    profile_cases(&mut out);
    points_cases(&mut out);
    analysis_cases(&mut out);
    out
}

/// Every file and directory under `dir`, relative.
fn tree_of(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() && !p.is_symlink() {
                stack.push(p);
            }
        }
    }
    out
}

#[derive(Debug)]
struct Outcome {
    name: String,
    /// What is wrong; empty when the case passed.
    problems: Vec<String>,
    exit: Option<i32>,
    stderr: String,
    command: String,
}

fn run_case(case: &Case) -> Outcome {
    let dir = tempfile::tempdir().unwrap();
    let logs = tempfile::tempdir().unwrap();
    let d = dir.path().display().to_string();
    for (path, input) in &case.inputs {
        let p = dir.path().join(path);
        match input {
            Input::File(bytes) => std::fs::write(&p, bytes).unwrap(),
            Input::Dir => std::fs::create_dir_all(&p).unwrap(),
        }
    }
    let before = tree_of(dir.path());
    let args: Vec<String> = case.args.iter().map(|a| a.replace("{dir}", &d)).collect();
    let (out_path, err_path) = (logs.path().join("stdout"), logs.path().join("stderr"));
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(&args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let mut problems = Vec::new();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            problems.push(format!(
                "still running after {} s: killed",
                TIMEOUT.as_secs()
            ));
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_path).unwrap()).into_owned();
    let exit = status.and_then(|s| s.code());
    if let Some(s) = status {
        match s.code() {
            Some(c) if case.exits.contains(&c) => {}
            Some(c) => problems.push(format!("exit {c}, expected {:?}", case.exits)),
            None => problems.push(format!("killed by a signal ({s})")),
        }
    }
    if stderr.contains("panicked") {
        problems.push("panicked".into());
    }
    for group in &case.names {
        let group: Vec<String> = group.iter().map(|n| n.replace("{dir}", &d)).collect();
        if !group.iter().any(|n| stderr.contains(n.as_str())) {
            problems.push(format!("stderr names none of {group:?}"));
        }
    }
    let after = tree_of(dir.path());
    let left: Vec<&String> = after.difference(&before).collect();
    let gone: Vec<&String> = before.difference(&after).collect();
    if !left.is_empty() {
        problems.push(format!("left behind {left:?}"));
    }
    if !gone.is_empty() {
        problems.push(format!("removed inputs {gone:?}"));
    }
    let shown: Vec<String> = args
        .iter()
        .map(|a| {
            let a = a.replace(&d, "TMP");
            if a.chars().count() > 80 {
                format!(
                    "{}…({} chars)",
                    a.chars().take(60).collect::<String>(),
                    a.chars().count()
                )
            } else {
                a
            }
        })
        .collect();
    Outcome {
        name: case.name.clone(),
        problems,
        exit,
        stderr: stderr.replace(&d, "TMP"),
        command: format!("hydrogas {}", shown.join(" ")),
    }
}

fn excerpt(s: &str) -> String {
    let s = s.trim();
    if s.chars().count() > 400 {
        format!("{}…", s.chars().take(400).collect::<String>())
    } else {
        s.to_string()
    }
}

#[test]
fn every_bad_input_exits_2_names_its_file_and_key_and_leaves_nothing_behind() {
    let cases = corpus();
    let names: BTreeSet<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    results_file();
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..WORKERS {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                let o = run_case(case);
                outcomes.lock().unwrap().push(o);
            });
        }
    });
    let mut outcomes = outcomes.into_inner().unwrap();
    outcomes.sort_by(|a, b| a.name.cmp(&b.name));
    let mut by_problem = std::collections::BTreeMap::<String, usize>::new();
    for o in &outcomes {
        for p in &o.problems {
            let kind = p
                .split([',', '[', '('])
                .next()
                .unwrap_or(p)
                .trim()
                .to_string();
            *by_problem.entry(kind).or_default() += 1;
        }
    }
    let failed: Vec<&Outcome> = outcomes.iter().filter(|o| !o.problems.is_empty()).collect();
    println!(
        "bad-input corpus: {} cases, {} passed, {} failed",
        outcomes.len(),
        outcomes.len() - failed.len(),
        failed.len(),
    );
    let mut groups = std::collections::BTreeMap::<String, usize>::new();
    for o in &outcomes {
        let group: String = o.name.split('/').next().unwrap_or("").to_string();
        *groups.entry(group).or_default() += 1;
    }
    println!("cases by group: {groups:?}");
    println!("problems: {by_problem:?}");
    for o in &failed {
        println!(
            "FAIL {}\n  $ {}\n  exit {:?}: {}\n  stderr: {}",
            o.name,
            o.command,
            o.exit,
            o.problems.join("; "),
            excerpt(&o.stderr).replace('\n', "\n          ")
        );
    }
    assert!(
        failed.is_empty(),
        "{} bad-input cases failed: {:?}",
        failed.len(),
        failed.iter().map(|o| o.name.as_str()).collect::<Vec<_>>()
    );
}

/// The studies the corpus starts from are good: each passes `check`, so a case fails for
/// the one thing it changes.
#[test]
fn the_corpus_starts_from_valid_studies() {
    let mut cases = vec![("defaults".to_string(), study_text(&defaults()))];
    for (kind, table, _) in terrain_kinds() {
        cases.push((kind.to_string(), study_text(&terrain_study(kind, &table))));
    }
    let mut tree = terrain_study(
        "iso8608",
        &[
            ("gd_n0_m3", Value::Float(1e-6)),
            ("length_m", Value::Float(100.0)),
        ],
    );
    set(&mut tree, "in_plane.hull_mass_kg", Value::Float(57400.0));
    cases.push(("iso8608-gd".into(), study_text(&tree)));
    for (name, text) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("study.toml"), text).unwrap();
        std::fs::write(dir.path().join("profile.csv"), profile_csv()).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
            .args([
                "check",
                dir.path().join("study.toml").to_str().unwrap(),
                "--threads",
                "1",
            ])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
