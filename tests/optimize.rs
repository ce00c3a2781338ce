//! `hydrogas optimize`: the bundled problem against a dense design of experiments, resume after
//! kill -9, independence of threads and batches, and the errors it gives.

mod common;

use common::{hydrogas, run_ok, study};
use std::path::Path;

/// The files an optimisation wrote, by name, with their bytes (run logs, which hold times, and
/// hidden temporaries left out).
fn written(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            !n.starts_with('.') && !n.ends_with(".run.json")
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// A small version of the bundled problem: two terrain classes and a short course.
fn small_study(dir: &Path) -> String {
    let text = std::fs::read_to_string(study("optimize_skyhook.toml")).unwrap();
    let small = text
        .replace(
            "\"terrain.class\" = [\"D\", \"E\", \"F\"]",
            "\"terrain.class\" = [\"D\", \"F\"]",
        )
        .replace("count = 4096", "count = 64");
    assert_ne!(small, text);
    let path = dir.join("small_optimize.toml");
    std::fs::write(&path, small).unwrap();
    path.display().to_string()
}

fn optimize_args<'a>(study: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "optimize",
        study,
        "-o",
        out,
        "--backend",
        "cpu",
        "-q",
        "--minimize",
        "accel_rms_mps2",
        "--minimize",
        "sws_range_m",
        "--where",
        "sws_used_fraction < 1",
    ];
    for (key, default) in [("--population", "8"), ("--generations", "4")] {
        if !extra.contains(&key) {
            args.extend([key, default]);
        }
    }
    args.extend_from_slice(extra);
    args
}

#[test]
fn the_front_reaches_the_design_of_experiments_with_a_tenth_of_its_evaluations() {
    let dir = tempfile::tempdir().unwrap();
    let doe = dir.path().join("doe.arrow").display().to_string();
    let opt = format!("{}/opt/", dir.path().display());
    let s = study("optimize_skyhook.toml");
    // The dense design of experiments: the study as it stands, 4096 Sobol' designs.
    run_ok(&["run", &s, "-o", &doe, "--backend", "cpu", "-q"]);
    // The optimiser, as the study's header and the README give it: 40 × (1 + 9) = 400 designs
    // (not `-q`: the comparison table is read).
    let args: Vec<&str> = optimize_args(
        &s,
        &opt,
        &[
            "--population",
            "40",
            "--generations",
            "9",
            "--reference",
            "3.92,0.194",
            "--compare",
            &doe,
        ],
    )
    .into_iter()
    .filter(|a| *a != "-q")
    .collect();
    let out = run_ok(&args);
    let printed = String::from_utf8_lossy(&out.stdout).into_owned();
    eprintln!("{printed}");
    let row = |name: &str| -> Vec<String> {
        printed
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no `{name}` row in {printed}"))
            .split_whitespace()
            .map(str::to_string)
            .collect()
    };
    let doe_row = row("design of experiments");
    let opt_row = row("NSGA-II");
    let (doe_evaluations, doe_hv): (f64, f64) =
        (doe_row[3].parse().unwrap(), doe_row[4].parse().unwrap());
    let (opt_evaluations, opt_hv): (f64, f64) =
        (opt_row[1].parse().unwrap(), opt_row[4].parse().unwrap());
    assert_eq!(doe_evaluations, 4096.0);
    assert_eq!(opt_evaluations, 400.0);
    assert!(opt_evaluations <= 0.1 * doe_evaluations);
    assert!(
        opt_hv >= 0.99 * doe_hv,
        "optimiser {opt_hv} against the design of experiments {doe_hv}"
    );
    let front = common::table(&Path::new(&opt).join("front.arrow"));
    assert!(front.num_rows() > 1);
    for name in ["hypervolume.svg", "front.svg"] {
        let svg = std::fs::read_to_string(Path::new(&opt).join(name)).unwrap();
        roxmltree::Document::parse(&svg).expect("well-formed SVG");
    }
}

#[test]
fn a_resumed_optimisation_writes_the_bytes_of_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path());
    let whole = format!("{}/whole/", dir.path().display());
    run_ok(&optimize_args(&s, &whole, &[]));
    let whole_files = written(Path::new(&whole));
    let names: Vec<&str> = whole_files.iter().map(|(n, _)| n.as_str()).collect();
    assert!(names.contains(&"checkpoint.json") && names.contains(&"front.arrow"));
    assert!(
        names.contains(&"generation-0004.arrow") && names.contains(&"generation-0004.runs.arrow")
    );
    // Other threads and batches: the same bytes.
    let other = format!("{}/other/", dir.path().display());
    run_ok(&optimize_args(
        &s,
        &other,
        &["--threads", "1", "--batch-runs", "5"],
    ));
    assert_eq!(written(Path::new(&other)), whole_files);
    // Killed (SIGKILL) once its first generation is checkpointed, then resumed.
    let killed = format!("{}/killed/", dir.path().display());
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(optimize_args(&s, &killed, &[]))
        .spawn()
        .unwrap();
    let checkpoint = Path::new(&killed).join("checkpoint.json");
    let start = std::time::Instant::now();
    while !checkpoint.exists() && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(checkpoint.exists());
    let finished = Path::new(&killed).join("front.arrow").exists();
    eprintln!("killed: {status:?}, finished before the kill: {finished}");
    // Without --resume the directory is refused; with it the run continues.
    let refused = hydrogas(&optimize_args(&s, &killed, &[]));
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    run_ok(&optimize_args(&s, &killed, &["--resume"]));
    assert_eq!(written(Path::new(&killed)), whole_files);
    // A resume of a finished optimisation changes nothing.
    run_ok(&optimize_args(&s, &killed, &["--resume"]));
    assert_eq!(written(Path::new(&killed)), whole_files);
    // A resume may ask for more generations: the same bytes as a longer uninterrupted run.
    let longer = format!("{}/longer/", dir.path().display());
    run_ok(&optimize_args(&s, &longer, &["--generations", "6"]));
    run_ok(&optimize_args(
        &s,
        &killed,
        &["--resume", "--generations", "6"],
    ));
    assert_eq!(written(Path::new(&killed)), written(Path::new(&longer)));
    // Fewer than it has finished is refused.
    let fewer = hydrogas(&optimize_args(
        &s,
        &killed,
        &["--resume", "--generations", "2"],
    ));
    assert_eq!(fewer.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&fewer.stderr).contains("--generations"));
    // A resume asking for another optimisation is refused, naming the checkpoint.
    let other = hydrogas(&optimize_args(
        &s,
        &killed,
        &["--resume", "--robust", "worst"],
    ));
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("checkpoint.json"));
}

#[test]
fn generations_record_every_design_with_rank_crowding_and_survival() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path());
    let out = format!("{}/o/", dir.path().display());
    // A constraint only some designs meet.
    run_ok(&optimize_args(&s, &out, &["--where", "sws_range_m < 0.17"]));
    let mut survivors = 0;
    for g in 0..=4 {
        let t = common::table(&Path::new(&out).join(format!("generation-{g:04}.arrow")));
        assert_eq!(t.num_rows(), 8);
        let runs = common::table(&Path::new(&out).join(format!("generation-{g:04}.runs.arrow")));
        assert_eq!(runs.num_rows(), 8 * 2);
        let feasible = t.column_by_name("feasible").unwrap();
        let feasible = feasible
            .as_any()
            .downcast_ref::<arrow::array::BooleanArray>()
            .unwrap();
        let sws = common::f64_col(&t, "sws_range_m_mean");
        let violation = common::f64_col(&t, "violation");
        for i in 0..8 {
            assert_eq!(
                feasible.value(i),
                sws.value(i) < 0.17 && common::f64_col(&t, "sws_used_fraction_mean").value(i) < 1.0
            );
            assert_eq!(violation.value(i) == 0.0, feasible.value(i));
        }
        let survived = t.column_by_name("survived").unwrap();
        let survived = survived
            .as_any()
            .downcast_ref::<arrow::array::BooleanArray>()
            .unwrap();
        survivors += (0..8).filter(|&i| survived.value(i)).count();
        assert!(common::u32_col(&t, "rank").iter().all(|r| r.unwrap() >= 1));
    }
    assert!(
        survivors >= 8,
        "the final population came from some generation"
    );
    let front = common::table(&Path::new(&out).join("front.arrow"));
    let sws = common::f64_col(&front, "sws_range_m_mean");
    assert!((0..front.num_rows()).all(|i| sws.value(i) < 0.17));
}

#[test]
fn optimize_refuses_what_it_cannot_do() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path());
    let d = |n: &str| dir.path().join(n).display().to_string();
    for (args, key) in [
        (vec!["--population", "7"], "--population"),
        (vec!["--population", "2"], "--population"),
        (vec!["--minimize", "design_id"], "--minimize"),
        (vec!["--where", "sws_used_fraction <"], "--where"),
        (vec!["--reference", "1"], "--reference"),
        (vec!["--generations", "1000000"], "--generations"),
    ] {
        let out = d("x");
        let mut all = optimize_args(&s, &out, &[]);
        all.extend(args);
        let r = hydrogas(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains(key), "{err}");
    }
    // A directory holding files no optimisation wrote.
    std::fs::create_dir_all(d("foreign")).unwrap();
    std::fs::write(dir.path().join("foreign/notes.txt"), "mine").unwrap();
    let r = hydrogas(&optimize_args(&s, &d("foreign"), &[]));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("notes.txt"));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("foreign/notes.txt")).unwrap(),
        "mine"
    );
    // A simulation setting is no design parameter.
    let text = std::fs::read_to_string(&s).unwrap();
    let simulated = d("simulated.toml");
    std::fs::write(
        &simulated,
        text.replace(
            "[sample.factors]\n",
            "[sample.factors]\n\"simulation.dt_s\" = { distribution = \"uniform\", min = 2e-4, max = 5e-4 }\n",
        ),
    )
    .unwrap();
    let r = hydrogas(&optimize_args(&simulated, &d("z"), &[]));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("simulation.dt_s"));
    // A swept design parameter would be held fixed by the optimiser.
    let swept = d("swept.toml");
    std::fs::write(
        &swept,
        text.replace("[sweep]\n", "[sweep]\n\"control.pid.kd\" = [0.0, 0.01]\n"),
    )
    .unwrap();
    let r = hydrogas(&optimize_args(&swept, &d("y"), &[]));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("sweep.\"control.pid.kd\""));
}

/// A program's point (an optimiser's child) past the stable step is an invalid design of its
/// generation, while the same point in a study's own sample refuses the study, as before.
#[test]
fn a_given_point_past_the_stable_step_is_an_invalid_design() {
    use hydrogas::study::plan::{DesignState, Plan};
    use hydrogas::study::sample::Method;
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(study("optimize_skyhook.toml"))
        .unwrap()
        .replace("count = 4096", "count = 4")
        .replace(
            "[sample.factors]\n",
            "[sample.factors]\n\"vehicle.contact_stiffness_n_per_m\" = { distribution = \"log_uniform\", min = 1.0e6, max = 1.0e11 }\n",
        );
    let path = dir.path().join("stiff.toml");
    std::fs::write(&path, &text).unwrap();
    let mut st = hydrogas::study::Study::load(&path).unwrap();
    let spec = st.sample.as_mut().unwrap();
    spec.method = Method::Given;
    let k = spec.factors.len();
    spec.given = vec![vec![0.0; k], vec![1.0; k]];
    let plan = Plan::new(st.clone()).unwrap();
    assert!(matches!(plan.designs[0].state, DesignState::Ready(..)));
    match &plan.designs[1].state {
        DesignState::Invalid(m) => assert!(m.contains("stable step"), "{m}"),
        other => panic!("expected an invalid design, got {other:?}"),
    }
    // A grid over the same range reaches the stiff corner: the study is refused, naming dt.
    let grid = text.replace(
        "method = \"sobol\"\ncount = 4",
        "method = \"grid\"\nlevels = 2",
    );
    std::fs::write(&path, grid).unwrap();
    let e = Plan::new(hydrogas::study::Study::load(&path).unwrap()).unwrap_err();
    assert!(e.to_string().contains("simulation.dt_s"), "{e}");
}
