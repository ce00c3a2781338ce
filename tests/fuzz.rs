//! Property tests of the two parsers that take text from the user: `--where` filters and study
//! files. Whatever the text, they answer with a value or an error, never a panic; a filter
//! that parses evaluates as its grammar says, and every study error is an input error naming
//! the study file.

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::analysis::filter::{Expr, MAX_CHARS, MAX_NESTING};
use hydrogas::error::Error;
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

fn config(cases: u32) -> Config {
    Config {
        cases,
        // A failure prints its (shrunk) input; nothing is written next to the tests.
        failure_persistence: None,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------------
// `--where`
// ---------------------------------------------------------------------------------------------

const ROWS: usize = 6;

/// The numeric columns of the test batch: their cells as f64 (None: null).
fn numeric_columns() -> Vec<(&'static str, Vec<Option<f64>>)> {
    vec![
        (
            "a",
            vec![
                Some(0.0),
                Some(1.5),
                Some(f64::NAN),
                None,
                Some(f64::NEG_INFINITY),
                Some(-2.0),
            ],
        ),
        (
            "u",
            vec![Some(0.0), Some(1.0), Some(7.0), Some(1e6), None, Some(3.0)],
        ),
        (
            "w",
            vec![Some(5.0), None, Some(0.0), Some(2.0), Some(2.0), Some(9.0)],
        ),
        (
            "control.csky_ns_per_m",
            vec![
                Some(0.0),
                Some(15000.0),
                Some(30000.0),
                Some(15000.0),
                Some(-1.0),
                None,
            ],
        ),
        (
            "x y",
            vec![
                Some(1.0),
                Some(2.0),
                Some(3.0),
                Some(4.0),
                Some(5.0),
                Some(6.0),
            ],
        ),
    ]
}

fn text_column() -> Vec<Option<&'static str>> {
    vec![
        Some("ok"),
        Some("diverged"),
        None,
        Some(""),
        Some("ok"),
        Some("Ok"),
    ]
}

fn batch() -> &'static RecordBatch {
    static BATCH: OnceLock<RecordBatch> = OnceLock::new();
    BATCH.get_or_init(|| {
        let mut fields = Vec::new();
        let mut columns: Vec<ArrayRef> = Vec::new();
        for (name, cells) in numeric_columns() {
            let column: ArrayRef = match name {
                "u" => Arc::new(UInt64Array::from(
                    cells
                        .iter()
                        .map(|c| c.map(|x| x as u64))
                        .collect::<Vec<_>>(),
                )),
                "w" => Arc::new(UInt32Array::from(
                    cells
                        .iter()
                        .map(|c| c.map(|x| x as u32))
                        .collect::<Vec<_>>(),
                )),
                _ => Arc::new(Float64Array::from(cells)),
            };
            fields.push(Field::new(name, column.data_type().clone(), true));
            columns.push(column);
        }
        fields.push(Field::new("status", DataType::Utf8, true));
        columns.push(Arc::new(StringArray::from(text_column())));
        // A type the filter does not compare.
        fields.push(Field::new("flag", DataType::Boolean, true));
        columns.push(Arc::new(BooleanArray::from(vec![
            Some(true),
            None,
            Some(false),
            Some(true),
            Some(false),
            Some(true),
        ])));
        RecordBatch::try_new(Arc::new(Schema::new(fields)), columns).unwrap()
    })
}

/// Parses `text`; when it parses, evaluates and applies it to the batch. Any outcome but a
/// panic is fine; an evaluation error names one of the filter's columns.
fn parse_and_apply(text: &str) {
    let Ok(e) = Expr::parse(text) else { return };
    match e.rows(batch()) {
        Ok(rows) => {
            assert_eq!(rows.len(), ROWS);
            let kept = e.apply(batch()).unwrap();
            assert_eq!(kept.num_rows(), rows.iter().filter(|&&r| r).count());
        }
        Err(m) => assert!(
            e.columns().iter().any(|c| m.contains(&format!("`{c}`"))),
            "{text:?}: {m}"
        ),
    }
}

/// Words and symbols of the filter language, and a few that are not.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "((",
    "))",
    "not",
    "and",
    "or",
    "a",
    "u",
    "w",
    "status",
    "flag",
    "nope",
    "control.csky_ns_per_m",
    "`x y`",
    "`not`",
    "`",
    "\"",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "!",
    "=>",
    "0",
    "-3",
    "1.5",
    "2.5e6",
    "1e400",
    "-1e-400",
    "+",
    "-",
    ".",
    "..",
    "0x10",
    "nan",
    "inf",
    "\"ok\"",
    "\"\"",
    "\"a b\"",
    "é",
    "\u{0}",
    ",",
    ";",
];

fn token_soup() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(prop::sample::select(TOKENS), 0..60),
        prop::bool::ANY,
    )
        .prop_map(|(tokens, spaced)| tokens.join(if spaced { " " } else { "" }))
}

/// A filter as a tree, with the rows it should keep.
#[derive(Clone, Debug)]
enum Tree {
    Num(usize, &'static str, f64),
    Text(&'static str, String),
    Not(Box<Tree>),
    Or(Vec<Tree>),
    And(Vec<Tree>),
    /// Parentheses that change nothing.
    Group(Box<Tree>),
}

const OPS: &[&str] = &["==", "!=", "<", "<=", ">", ">="];

fn holds(op: &str, o: Option<std::cmp::Ordering>) -> bool {
    let Some(o) = o else { return false };
    match op {
        "==" => o.is_eq(),
        "!=" => o.is_ne(),
        "<" => o.is_lt(),
        "<=" => o.is_le(),
        ">" => o.is_gt(),
        ">=" => o.is_ge(),
        _ => unreachable!(),
    }
}

impl Tree {
    fn text(&self) -> String {
        let group = |t: &Tree| match t {
            Tree::Or(_) | Tree::And(_) => format!("({})", t.text()),
            _ => t.text(),
        };
        match self {
            Tree::Num(c, op, v) => {
                let name = numeric_columns()[*c].0;
                let name = if name.contains(' ') || name.len().is_multiple_of(2) {
                    format!("`{name}`")
                } else {
                    name.to_string()
                };
                format!("{name} {op} {v:?}")
            }
            Tree::Text(op, v) => format!("status {op} \"{v}\""),
            Tree::Not(t) => format!("not {}", group(t)),
            Tree::Or(ts) => ts.iter().map(group).collect::<Vec<_>>().join(" or "),
            Tree::And(ts) => ts.iter().map(group).collect::<Vec<_>>().join(" and "),
            Tree::Group(t) => format!("({})", t.text()),
        }
    }

    fn rows(&self) -> Vec<bool> {
        match self {
            Tree::Num(c, op, v) => numeric_columns()[*c]
                .1
                .iter()
                .map(|x| x.is_some_and(|x| holds(op, x.partial_cmp(v))))
                .collect(),
            Tree::Text(op, v) => text_column()
                .iter()
                .map(|x| x.is_some_and(|x| holds(op, Some(x.cmp(v.as_str())))))
                .collect(),
            Tree::Not(t) => t.rows().iter().map(|r| !r).collect(),
            Tree::Or(ts) => (0..ROWS).map(|i| ts.iter().any(|t| t.rows()[i])).collect(),
            Tree::And(ts) => (0..ROWS).map(|i| ts.iter().all(|t| t.rows()[i])).collect(),
            Tree::Group(t) => t.rows(),
        }
    }

    /// `(` and `not` open around the deepest comparison, as the parser counts them.
    fn nesting(&self) -> usize {
        let inner = |t: &Tree| match t {
            Tree::Or(_) | Tree::And(_) => 1 + t.nesting(),
            _ => t.nesting(),
        };
        match self {
            Tree::Num(..) | Tree::Text(..) => 0,
            Tree::Not(t) => 1 + inner(t),
            Tree::Or(ts) | Tree::And(ts) => ts.iter().map(inner).max().unwrap_or(0),
            Tree::Group(t) => 1 + t.nesting(),
        }
    }
}

fn tree() -> impl Strategy<Value = Tree> {
    let number = prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(1.5),
        Just(15000.0),
        Just(-2.0),
        Just(1e300),
        -1e6..1e6f64,
    ];
    let leaf = prop_oneof![
        (
            0..numeric_columns().len(),
            prop::sample::select(OPS),
            number
        )
            .prop_map(|(c, op, v)| Tree::Num(c, op, v)),
        (prop::sample::select(OPS), "[a-zA-Z ]{0,8}").prop_map(|(op, v)| Tree::Text(op, v)),
    ];
    leaf.prop_recursive(8, 96, 4, |inner| {
        prop_oneof![
            inner.clone().prop_map(|t| Tree::Not(Box::new(t))),
            inner.clone().prop_map(|t| Tree::Group(Box::new(t))),
            prop::collection::vec(inner.clone(), 2..5).prop_map(Tree::Or),
            prop::collection::vec(inner, 2..5).prop_map(Tree::And),
        ]
    })
}

proptest! {
    #![proptest_config(config(4000))]

    #[test]
    fn any_text_parses_or_is_an_error(text in any::<String>()) {
        parse_and_apply(&text);
    }

    #[test]
    fn any_token_soup_parses_or_is_an_error(text in token_soup()) {
        parse_and_apply(&text);
    }
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn a_well_formed_filter_keeps_the_rows_its_grammar_says(t in tree()) {
        let text = t.text();
        let e = Expr::parse(&text);
        if t.nesting() > MAX_NESTING || text.chars().count() > MAX_CHARS {
            prop_assert!(e.is_err(), "{text}");
        } else {
            let e = e.map_err(|m| TestCaseError::fail(format!("{text}: {m}")))?;
            prop_assert_eq!(e.rows(batch()).unwrap(), t.rows(), "{}", text);
        }
    }

    /// Nesting of `(` and `not` around a well-formed filter, from none to well past the limit:
    /// within it the filter parses and means what it meant, past it the error gives the depth.
    #[test]
    fn nesting_past_the_limit_is_an_error_naming_the_depth(
        t in tree(),
        wraps in prop::collection::vec(prop::bool::ANY, 0..3 * MAX_NESTING),
    ) {
        let mut text = t.text();
        // A bare `or`/`and` chain needs parentheses under its first `not`.
        let mut chain = matches!(t, Tree::Or(_) | Tree::And(_));
        let mut depth = t.nesting();
        let mut nots = 0;
        for &paren in wraps.iter().rev() {
            text = if paren {
                format!("({text})")
            } else if chain {
                nots += 1;
                depth += 1;
                format!("not ({text})")
            } else {
                nots += 1;
                format!("not {text}")
            };
            depth += 1;
            chain = false;
        }
        match Expr::parse(&text) {
            Ok(e) => {
                prop_assert!(depth <= MAX_NESTING, "{} levels parsed: {}", depth, text);
                let want: Vec<bool> = t.rows().iter().map(|&r| r ^ (nots % 2 == 1)).collect();
                prop_assert_eq!(e.rows(batch()).unwrap(), want, "{}", text);
            }
            Err(m) if text.chars().count() > MAX_CHARS => {
                prop_assert!(m.contains("nests") || m.contains("characters long"), "{}", m);
            }
            Err(m) => {
                prop_assert!(depth > MAX_NESTING, "{}: {}", text, m);
                prop_assert!(
                    m.contains(&format!("nests {depth} levels")) && m.contains(&format!("at most {MAX_NESTING}")),
                    "{} levels: {}", depth, m
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Study files
// ---------------------------------------------------------------------------------------------

/// The bundled studies: path and text.
fn bundled() -> &'static [(PathBuf, String)] {
    static STUDIES: OnceLock<Vec<(PathBuf, String)>> = OnceLock::new();
    STUDIES.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
        let mut out: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                (p, text)
            })
            .collect();
        out.sort();
        assert!(out.len() >= 5, "the bundled studies in {}", dir.display());
        out
    })
}

/// Largest number of designs, and of terrain cases, for which a property runs `Plan::new`:
/// the plan resolves and linearises every design up front, which is the point of the test but
/// takes seconds at the study size limits (10^6 designs). Studies bigger than this are parsed
/// only; the size limits themselves are tested by the bad-input corpus (tests/bad_inputs.rs).
/// The largest bundled study, the design of experiments of `optimize_skyhook.toml`, has 4096.
const PLAN_AT_MOST: u64 = 4096;

/// An upper estimate of a parsed study's designs and terrain cases, from its axes.
fn plan_size(study: &Study) -> (u64, u64) {
    let (mut designs, mut terrains) = (1u64, 1u64);
    for (key, v) in &study.sweep {
        let n = match v {
            toml::Value::Array(a) => a.len() as u64,
            toml::Value::Table(t) => t
                .get("steps")
                .and_then(|s| s.as_integer())
                .map_or(1, |s| s.max(1) as u64),
            _ => 1,
        };
        let slot = if key.starts_with("terrain.") {
            &mut terrains
        } else {
            &mut designs
        };
        *slot = slot.saturating_mul(n.max(1));
    }
    designs = designs.saturating_mul(study.variants.len().max(1) as u64);
    if let Some(s) = &study.sample {
        let points = s.points().map_or(u64::MAX, |n| n as u64);
        designs = designs.saturating_mul(points.max(1));
    }
    (designs, terrains)
}

/// Parses the text as the study at `path` and, where it parses and is small, plans it. Every
/// error is an input error naming the file.
fn parse_and_plan(path: &Path, text: String) -> Result<(), TestCaseError> {
    let named = |e: Error, what: &str| -> Result<(), TestCaseError> {
        match &e {
            Error::Input { file, .. } if file == &path.display().to_string() => Ok(()),
            _ => Err(TestCaseError::fail(format!(
                "{what} answered an error that is not an input error naming {}: {e}",
                path.display()
            ))),
        }
    };
    let study = match Study::parse(path, text) {
        Ok(s) => s,
        Err(e) => return named(e, "Study::parse"),
    };
    let (designs, terrains) = plan_size(&study);
    if designs > PLAN_AT_MOST || terrains > PLAN_AT_MOST {
        return Ok(());
    }
    match Plan::new(study) {
        Ok(plan) => {
            prop_assert!(plan.runs() >= 1);
            Ok(())
        }
        Err(e) => named(e, "Plan::new"),
    }
}

/// Values a mutation writes in place of a value: wrong types, out of range, non-finite,
/// enormous, negative (each valid TOML; [`MALFORMED`] has those that are not).
const VALUES: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "nan",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967295",
    "4294967296",
    "100000",
    "0x7fffffff",
    "0o777",
    "0b101",
    "1_000",
    "1e",
    "\"text\"",
    "\"\"",
    "\"A\"",
    "\"Z\"",
    "\"passive\"",
    "\"measured\"",
    "\"in-plane\"",
    "'literal'",
    "\"\"\"multi\nline\"\"\"",
    "true",
    "false",
    "[]",
    "[1, 2, 3]",
    "[1, \"a\"]",
    "[[1], [2]]",
    "[nan, inf]",
    "[-1, 0, 1e300]",
    "{}",
    "{ from = 0, to = 1, steps = 3 }",
    "{ from = 0, to = 1, steps = 0 }",
    "{ from = 0, to = 1, steps = -5 }",
    "{ from = nan, to = inf, steps = 2 }",
    "{ from = 0, to = 1, steps = 3, by = 2 }",
    "{ distribution = \"uniform\", min = 1, max = 0 }",
    "{ distribution = \"normal\", mean = 0, std = -1 }",
    "{ distribution = \"choice\", values = [] }",
    "{ distribution = \"log_uniform\", min = -1, max = 1 }",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "=",
];

/// Values that are not TOML, or numbers TOML cannot hold.
const MALFORMED: &[&str] = &[
    "9223372036854775808",
    "18446744073709551615",
    "1__0",
    "01",
    ".5",
    "5.",
    "1e",
    "1e309",
    "\"unterminated",
    "",
    "=",
    "[",
    "{",
];

/// Lines a mutation inserts.
const LINES: &[&str] = &[
    "[sweep]",
    "[[variant]]",
    "[sample]",
    "[sample.factors]",
    "[study]",
    "[terrain]",
    "[simulation]",
    "[in_plane]",
    "[limits]",
    "[nope]",
    "[study",
    "[[sweep]]",
    "name = \"extra\"",
    "x = 1",
    "= 1",
    "a = = 1",
    "speed_kmh = [10, 20]",
    "speed_kmh = [-10, nan]",
    "\"control.csky_ns_per_m\" = [0, 1e300, -1]",
    "\"suspension.precharge_pa\" = { from = 1, to = 2, steps = 4 }",
    "\"terrain.realisation\" = [0, 1]",
    "\"terrain.class\" = [\"A\", \"Q\"]",
    "\"terrain.kind\" = [\"flat\", \"nope\"]",
    "\"no.such.path\" = [1]",
    "\"simulation.speed_kmh\" = [1]",
    "\"control.law\" = [\"passive\", 3]",
    "\"suspension.damper\" = [1]",
    "method = \"sobol\"",
    "method = \"grid\"",
    "count = 4",
    "levels = 3",
    "kind = \"measured\"",
    "file = \"missing.csv\"",
    "file = \"figures\"",
    "file = \"\"",
    "kind = \"iso8608\"",
    "class = \"C\"",
    "gd_n0_m3 = 1e-6",
    "station_positions_m = []",
    "station_positions_m = [1, 2, 3]",
    "station_positions_m = [4, 3, 2, 1, 0, -1, -2, -3, -4]",
    "model = \"in-plane\"",
    "seed = -1",
    "# a comment",
    "\u{feff}",
    "\t",
    "a.b.c = 1",
    "\"\" = 1",
];

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the value of the n-th `key = value` line.
    Value(usize, &'static str),
    /// Replace the value by a random number.
    Number(usize, f64),
    Integer(usize, i64),
    DeleteLine(usize),
    DuplicateLine(usize),
    InsertLine(usize, &'static str),
    InsertText(usize, String),
    /// Cut the text at a byte (moved to a character boundary).
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    prop_oneof![
        6 => (at, prop::sample::select(VALUES)).prop_map(|(i, v)| Mutation::Value(i, v)),
        1 => (at, prop::sample::select(MALFORMED)).prop_map(|(i, v)| Mutation::Value(i, v)),
        3 => (at, any::<f64>()).prop_map(|(i, v)| Mutation::Number(i, v)),
        1 => (at, any::<i64>()).prop_map(|(i, v)| Mutation::Integer(i, v)),
        2 => at.prop_map(Mutation::DeleteLine),
        1 => at.prop_map(Mutation::DuplicateLine),
        3 => (at, prop::sample::select(LINES)).prop_map(|(i, l)| Mutation::InsertLine(i, l)),
        1 => (at, "\\PC{0,40}").prop_map(|(i, s)| Mutation::InsertText(i, s)),
        1 => at.prop_map(Mutation::Truncate),
    ]
}

/// A float as TOML writes it (`nan`, `inf`, `1e300`, `-0.0`).
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

/// Replacements of values by values (the text stays TOML, so the study reaches its checks
/// and its plan more often).
fn value_mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    prop_oneof![
        3 => (at, prop::sample::select(VALUES)).prop_map(|(i, v)| Mutation::Value(i, v)),
        2 => (at, any::<f64>()).prop_map(|(i, v)| Mutation::Number(i, v)),
        1 => (at, prop::num::f64::NORMAL | prop::num::f64::ZERO).prop_map(|(i, v)| Mutation::Number(i, v)),
        1 => (at, -10i64..100_000).prop_map(|(i, v)| Mutation::Integer(i, v)),
    ]
}

fn mutate(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let assignments: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && !l.starts_with('[') && l.contains('=')
        })
        .collect();
    let set = |lines: &mut Vec<String>, i: usize, v: &str| {
        if assignments.is_empty() {
            return;
        }
        let n = assignments[i % assignments.len()];
        let key = lines[n].split('=').next().unwrap_or("").to_string();
        lines[n] = format!("{key}= {v}");
    };
    match m {
        Mutation::Value(i, v) => set(&mut lines, *i, v),
        Mutation::Number(i, v) => set(&mut lines, *i, &toml_float(*v)),
        Mutation::Integer(i, v) => set(&mut lines, *i, &v.to_string()),
        Mutation::DeleteLine(i) if !lines.is_empty() => {
            lines.remove(i % lines.len());
        }
        Mutation::DuplicateLine(i) if !lines.is_empty() => {
            let l = lines[i % lines.len()].clone();
            lines.insert(i % lines.len(), l);
        }
        Mutation::InsertLine(i, l) => lines.insert(i % (lines.len() + 1), l.to_string()),
        Mutation::InsertText(i, s) => lines.insert(i % (lines.len() + 1), s.clone()),
        Mutation::Truncate(i) => {
            let mut cut = i % (text.len() + 1);
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            return text[..cut].to_string();
        }
        _ => {}
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn any_text_is_a_study_or_an_input_error(text in any::<String>()) {
        let (path, _) = &bundled()[0];
        parse_and_plan(path, text)?;
    }

    #[test]
    fn a_bundled_study_with_a_header_and_any_text_is_a_study_or_an_input_error(
        study in any::<prop::sample::Index>(),
        text in "\\PC{0,200}",
    ) {
        let (path, _) = &bundled()[study.index(bundled().len())];
        parse_and_plan(path, format!("[study]\nname = \"x\"\n{text}\n"))?;
    }
}

proptest! {
    #![proptest_config(config(3000))]

    /// A bundled study with one to five mutations: values replaced by wrong types, huge,
    /// negative, non-finite or malformed ones, keys deleted or duplicated, lines and garbage
    /// inserted, the text cut short.
    #[test]
    fn a_mutated_bundled_study_is_a_study_or_an_input_error(
        study in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let (path, text) = &bundled()[study.index(bundled().len())];
        let mut text = text.clone();
        for m in &mutations {
            text = mutate(&text, m);
        }
        parse_and_plan(path, text)?;
    }
}

proptest! {
    #![proptest_config(config(3000))]

    /// A bundled study with one or two of its values replaced by other values.
    #[test]
    fn a_bundled_study_with_values_replaced_is_a_study_or_an_input_error(
        study in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(value_mutation(), 1..3),
    ) {
        let (path, text) = &bundled()[study.index(bundled().len())];
        let mut text = text.clone();
        for m in &mutations {
            text = mutate(&text, m);
        }
        parse_and_plan(path, text)?;
    }
}

/// Every bundled study parses and plans unmutated: the mutations start from valid text.
#[test]
fn the_bundled_studies_plan() {
    for (path, text) in bundled() {
        let study =
            Study::parse(path, text.clone()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (designs, terrains) = plan_size(&study);
        assert!(designs <= PLAN_AT_MOST && terrains <= PLAN_AT_MOST);
        Plan::new(study).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}
