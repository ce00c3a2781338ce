//! Untrusted inputs: study files and measured profiles that are not regular files, too big,
//! binary or full of terminal escape sequences are refused promptly (exit 2) with messages that
//! name the key and quote at most a short escaped excerpt; wrong `[terrain]` fields name their key.

mod common;

use common::{hydrogas, study};
use hydrogas::study::{Study, MAX_STUDY_BYTES};
use hydrogas::terrain::measured::MAX_PROFILE_BYTES;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How long a refused input may take before the test calls it a hang.
const TIMEOUT: Duration = Duration::from_secs(20);

/// Runs the binary, killed after [`TIMEOUT`] so that an input that hangs fails the test instead
/// of hanging it. Its output goes through files, so a chatty child cannot block on a full pipe.
fn hydrogas_within(dir: &Path, args: &[&str]) -> Output {
    let (out_path, err_path) = (dir.join("stdout"), dir.join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("hydrogas {args:?} still running after {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: std::fs::read(out_path).unwrap(),
        stderr: std::fs::read(err_path).unwrap(),
    }
}

/// A study over a measured profile at `file` (relative to the study), written into `dir`.
fn measured_study(dir: &Path, file: &str) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!("[study]\nname = \"m\"\n[terrain]\nkind = \"measured\"\nfile = \"{file}\"\n"),
    )
    .unwrap();
    p
}

/// Asserts exit status 2, a stderr that holds every needle, no raw control character but
/// newlines and is at most `max_bytes` long; the stderr.
fn refused(out: &Output, needles: &[&str], max_bytes: usize) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks `{n}`: {err}");
    }
    assert!(
        !err.chars().any(|c| c.is_control() && c != '\n'),
        "raw control characters on stderr: {err:?}"
    );
    assert!(
        err.len() <= max_bytes,
        "{} bytes on stderr: {err:?}",
        err.len()
    );
    err
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

#[test]
fn a_fifo_as_profile_or_study_is_refused_without_opening_it() {
    let dir = tempfile::tempdir().unwrap();
    mkfifo(&dir.path().join("road.csv"));
    let s = measured_study(dir.path(), "road.csv");
    let out = hydrogas_within(dir.path(), &["check", s.to_str().unwrap()]);
    refused(
        &out,
        &["road.csv", "terrain.file", "a regular file", "FIFO"],
        400,
    );
    let fifo = dir.path().join("study.toml");
    mkfifo(&fifo);
    let out = hydrogas_within(dir.path(), &["check", fifo.to_str().unwrap()]);
    refused(
        &out,
        &["study.toml", "the study file", "a regular file", "FIFO"],
        400,
    );
}

#[test]
fn devices_and_directories_are_refused_as_profile_and_as_study() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("folder")).unwrap();
    let folder = dir.path().join("folder");
    for (path, kind) in [
        ("/dev/zero", "a character device"),
        ("/dev/urandom", "a character device"),
        (folder.to_str().unwrap(), "a directory"),
    ] {
        if !Path::new(path).exists() {
            continue;
        }
        let s = measured_study(dir.path(), path);
        let out = hydrogas_within(dir.path(), &["check", s.to_str().unwrap()]);
        refused(&out, &[path, "terrain.file", kind], 400);
        let out = hydrogas_within(dir.path(), &["check", path]);
        refused(&out, &[path, "the study file", kind], 400);
    }
}

#[test]
fn files_over_the_size_limits_are_refused_before_they_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.csv");
    // Sparse: the limit is checked on the length, so nothing is read.
    std::fs::File::create(&big)
        .unwrap()
        .set_len(MAX_PROFILE_BYTES + 1)
        .unwrap();
    let s = measured_study(dir.path(), "big.csv");
    let out = hydrogas_within(dir.path(), &["check", s.to_str().unwrap()]);
    refused(
        &out,
        &[
            "big.csv",
            "terrain.file",
            &format!("at most {MAX_PROFILE_BYTES} bytes"),
        ],
        400,
    );
    let big_study = dir.path().join("big.toml");
    std::fs::File::create(&big_study)
        .unwrap()
        .set_len(MAX_STUDY_BYTES + 1)
        .unwrap();
    let out = hydrogas_within(dir.path(), &["check", big_study.to_str().unwrap()]);
    refused(
        &out,
        &[
            "big.toml",
            "the study file",
            &format!("at most {MAX_STUDY_BYTES} bytes"),
        ],
        400,
    );
}

#[test]
fn profile_errors_quote_only_a_short_escaped_excerpt() {
    let dir = tempfile::tempdir().unwrap();
    let s = measured_study(dir.path(), "road.csv");
    let garbage: Vec<u8> = (0..=255u8).cycle().take(100_000).collect();
    let mut long_header = b"\x1b]0;title\x07\x1b[31m".to_vec();
    long_header.extend(std::iter::repeat_n(b'a', 1 << 20));
    long_header.extend(b"\n1,2\n");
    let cases: [(&[u8], &[&str]); 4] = [
        (&garbage, &["line 2", "expected UTF-8 text", "`\\x80\\x81"]),
        (
            &long_header,
            &["line 1", "header", "\\u{1b}]0;title\\u{7}", "…"],
        ),
        (
            b"x_m,z_m\n0,0\n1,\x1b[2J\xc2\x9b\xe2\x80\xae\n",
            &["line 3", "column `z_m`", "`\\u{1b}[2J\\u{9b}\\u{202e}`"],
        ),
        (
            b"x_m,z_m\n0,0\n\xff\x1b[2J\n",
            &["line 3", "expected UTF-8 text", "`\\xff\\u{1b}[2J\\n`"],
        ),
    ];
    for (bytes, needles) in cases {
        std::fs::write(dir.path().join("road.csv"), bytes).unwrap();
        let out = hydrogas_within(dir.path(), &["check", s.to_str().unwrap()]);
        let err = refused(&out, needles, 400);
        assert!(!err.contains('\u{202e}'), "{err}");
    }
}

#[test]
fn escape_sequences_in_a_study_name_are_printed_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let p = study_with_a_hostile_name(dir.path());
    let ps = p.to_str().unwrap();
    let o = dir.path().join("c.arrow");
    prints_the_name_escaped(&["characteristics", ps, "-o", o.to_str().unwrap()]);
    // A raw ESC is not valid TOML: the error quotes the line, escaped.
    std::fs::write(&p, "[study]\nname = \"\x1b[2Jgone\"\n").unwrap();
    let err = refused(
        &hydrogas(&["check", ps]),
        &["line 2", "\\u{1b}[2Jgone"],
        1000,
    );
    assert!(!err.contains('\x1b'));
    // So do errors that quote a name.
    std::fs::write(
        &p,
        "[study]\nname = \"v\"\n[[variant]]\nname = \"\\u001b[2J\"\n[[variant]]\nname = \"\\u001b[2J\"\n",
    )
    .unwrap();
    refused(
        &hydrogas(&["check", ps]),
        &["variant[1].name", "\"\\u{1b}[2J\"", "variant[0]"],
        400,
    );
}

/// A study whose name holds escape sequences and a bidi override, written into `dir`.
fn study_with_a_hostile_name(dir: &Path) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        "[study]\nname = \"\\u001b]0;owned\\u0007\\u001b[31mred\\u202e\"\n[terrain]\nkind = \"half-sine-bump\"\nlength_m = 1.0\nheight_m = 0.05\n",
    )
    .unwrap();
    p
}

/// Asserts that the command succeeds and prints the hostile name escaped, nothing raw.
fn prints_the_name_escaped(args: &[&str]) {
    let out = hydrogas(args);
    assert!(out.status.success(), "{args:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("\\u{1b}]0;owned\\u{7}\\u{1b}[31mred\\u{202e}"),
        "{args:?}: {text}"
    );
    assert!(
        !text.chars().any(|c| c.is_control() && c != '\n') && !text.contains('\u{202e}'),
        "{args:?}: {text:?}"
    );
}

#[test]
fn check_prints_an_escaped_study_name() {
    let dir = tempfile::tempdir().unwrap();
    let p = study_with_a_hostile_name(dir.path());
    prints_the_name_escaped(&["check", p.to_str().unwrap()]);
}

/// Every kind's required fields (an acceptable value of each), one kind per row.
const KINDS: [(&str, &[(&str, &str)]); 10] = [
    ("flat", &[("length_m", "100.0")]),
    (
        "sine",
        &[
            ("wavelength_m", "4.0"),
            ("amplitude_m", "0.1"),
            ("waves", "3"),
        ],
    ),
    (
        "haversine",
        &[("wavelength_m", "4.0"), ("height_m", "0.1"), ("waves", "3")],
    ),
    (
        "half-sine-bump",
        &[("length_m", "1.0"), ("height_m", "0.1")],
    ),
    (
        "trapezoid",
        &[("ramp_m", "1.0"), ("top_m", "1.0"), ("height_m", "0.1")],
    ),
    ("step", &[("height_m", "0.1")]),
    ("iso8608", &[("length_m", "100.0")]),
    ("rms-elevation", &[("rms_m", "0.02"), ("length_m", "100.0")]),
    ("measured", &[("file", "\"road.csv\"")]),
    ("pothole", &[("length_m", "1.0"), ("depth_m", "0.1")]),
];

/// The study of one terrain `kind` with `fields`, its `[terrain]` header on line 3.
fn terrain_study(kind: &str, fields: &[(&str, &str)]) -> String {
    let mut s = format!("[study]\nname = \"t\"\n[terrain]\nkind = \"{kind}\"\n");
    if kind == "iso8608" {
        s.push_str("class = \"C\"\n");
    }
    for (k, v) in fields {
        s.push_str(&format!("{k} = {v}\n"));
    }
    s
}

/// The message of the input error that parsing `text` gives.
fn parse_error(text: String) -> String {
    let e = Study::parse(Path::new("s.toml"), text).expect_err("an input error");
    assert_eq!(e.exit_code(), 2, "{e}");
    e.to_string()
}

#[test]
fn every_terrain_error_names_its_key() {
    for (kind, required) in KINDS {
        Study::parse(Path::new("s.toml"), terrain_study(kind, required))
            .unwrap_or_else(|e| panic!("{kind}: {e}"));
        for (i, (key, value)) in required.iter().enumerate() {
            let mut fields = required.to_vec();
            fields.remove(i);
            let m = parse_error(terrain_study(kind, &fields));
            for needle in [
                format!("key `terrain.{key}`: expected a"),
                format!("a `{kind}` course needs it"),
                "got none".into(),
                "line 3".into(),
            ] {
                assert!(m.contains(&needle), "{kind} without {key}: {m}");
            }
            let wrong = if value.starts_with('"') { "3" } else { "\"x\"" };
            let mut fields = required.to_vec();
            fields[i] = (key, wrong);
            let m = parse_error(terrain_study(kind, &fields));
            let given = if wrong == "3" {
                "integer `3`"
            } else {
                "string \"x\""
            };
            for needle in [
                format!("key `terrain.{key}`: invalid type: {given}, expected"),
                "line 3".into(),
            ] {
                assert!(m.contains(&needle), "{kind} with {key} = {wrong}: {m}");
            }
        }
        let mut fields = required.to_vec();
        fields.push(("lenght_m", "1.0"));
        let m = parse_error(terrain_study(kind, &fields));
        assert!(
            m.contains(&format!(
                "key `terrain.lenght_m`: unknown for a `{kind}` course; expected `kind` or one of `"
            )),
            "{kind}: {m}"
        );
        if kind != "flat" {
            let mut fields = required.to_vec();
            fields.push(("lead_in_m", "[1]"));
            let m = parse_error(terrain_study(kind, &fields));
            assert!(
                m.contains("key `terrain.lead_in_m`: invalid type: sequence, expected f64"),
                "{kind}: {m}"
            );
        }
    }
    for (kind, given) in [("\"sines\"", "got \"sines\""), ("4", "got 4")] {
        let m = parse_error(format!(
            "[study]\nname = \"t\"\n[terrain]\nkind = {kind}\nlength_m = 1.0\n"
        ));
        assert!(
            m.contains("key `terrain.kind`: expected one of `flat`, `sine`")
                && m.contains("`pothole`")
                && m.contains(given),
            "{m}"
        );
    }
    let m = parse_error("[study]\nname = \"t\"\n[terrain]\nlength_m = 1.0\n".into());
    assert!(
        m.contains("key `terrain.kind`: expected one of `flat`") && m.contains("got none"),
        "{m}"
    );
    let m = parse_error(terrain_study(
        "iso8608",
        &[("length_m", "100.0"), ("amplitudes", "\"rayleigh\"")],
    ));
    assert!(
        m.contains("key `terrain.amplitudes`: unknown variant `rayleigh`"),
        "{m}"
    );
}

#[test]
fn a_swept_terrain_field_of_the_wrong_type_names_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    std::fs::write(
        &p,
        format!(
            "{}[sweep]\n\"terrain.height_m\" = [\"x\", \"y\"]\n",
            terrain_study("step", &[("height_m", "0.1")])
        ),
    )
    .unwrap();
    refused(
        &hydrogas(&["check", p.to_str().unwrap()]),
        &["key `terrain.height_m`: invalid type: string \"x\""],
        600,
    );
}

#[test]
fn wrong_types_in_other_sections_show_the_key_and_its_line() {
    for (section, key, line) in [
        ("suspension", "arm_length_m", "line 4"),
        ("suspension.damper", "bleed_area_m2", "line 4"),
        ("control.pid", "kp", "line 4"),
    ] {
        let m = parse_error(format!("[study]\nname = \"t\"\n[{section}]\n{key} = [1]\n"));
        assert!(
            m.contains(line) && m.contains(&format!("{key} = [1]")) && m.contains("invalid type"),
            "{section}.{key}: {m}"
        );
    }
}

#[test]
fn range_errors_show_the_value_given() {
    let iso = |extra: &str| {
        parse_error(format!(
            "[study]\nname = \"t\"\n[terrain]\nkind = \"iso8608\"\nlength_m = 100.0\n{extra}"
        ))
    };
    for (extra, needle) in [
        (
            "class = \"Z\"\n",
            "key `terrain.class`: expected an ISO 8608 class, \"A\" to \"H\", got \"Z\"",
        ),
        (
            "class = \"C\"\ngd_n0_m3 = 1e-4\n",
            "expected exactly one of `class` and `gd_n0_m3`, got class \"C\" and gd_n0_m3 0.0001",
        ),
        (
            "",
            "expected exactly one of `class` and `gd_n0_m3`, got neither",
        ),
    ] {
        let m = iso(extra);
        assert!(m.contains(needle), "{extra}: {m}");
    }
    let m = parse_error(terrain_study("measured", &[("file", "\" \"")]));
    assert!(
        m.contains("key `terrain.file`") && m.contains("got \" \""),
        "{m}"
    );
    let m = parse_error(
        terrain_study("step", &[("height_m", "0.1")]) + "[in_plane]\nstation_positions_m = []\n",
    );
    assert!(
        m.contains("key `in_plane.station_positions_m`") && m.contains("got 0 stations"),
        "{m}"
    );
    let m = parse_error(terrain_study(
        "sine",
        &[
            ("wavelength_m", "4.0"),
            ("amplitude_m", "0.1"),
            ("waves", "0"),
        ],
    ));
    assert!(
        m.contains("key `terrain.waves`: expected at least 1 wave, got 0"),
        "{m}"
    );
    let m = parse_error(terrain_study(
        "rms-elevation",
        &[("rms_m", "-0.02"), ("length_m", "100.0")],
    ));
    assert!(
        m.contains("key `terrain.rms_m`: expected a positive rms elevation in m, got -0.02"),
        "{m}"
    );
}

#[test]
fn duplicate_variant_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    std::fs::write(
        &p,
        "[study]\nname = \"v\"\n[[variant]]\nname = \"a\"\n[[variant]]\nname = \"b\"\n[[variant]]\nname = \"a\"\n\"control.law\" = \"skyhook-on-off\"\n",
    )
    .unwrap();
    refused(
        &hydrogas(&["check", p.to_str().unwrap()]),
        &[
            "s.toml",
            "key `variant[2].name`",
            "got \"a\"",
            "the name of variant[0]",
        ],
        400,
    );
}

#[test]
fn a_failed_write_of_the_output_exits_1() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    let out = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(["check", &study("paper_csky_sweep.toml")])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
}
