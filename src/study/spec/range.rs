//! A parameter outside its physical range ([`RangeError`]: the key, what was expected, what was
//! given) and the checker that collects them.

/// A parameter outside its physical range: which key, what was expected, what was given.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeError {
    pub key: String,
    pub expected: String,
    pub got: String,
}

impl std::fmt::Display for RangeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "key `{}`: expected {}, got {}",
            self.key, self.expected, self.got
        )
    }
}

pub(super) struct Checker {
    pub(super) errors: Vec<RangeError>,
}

impl Checker {
    /// Checks a number: `ok` and finite.
    pub(super) fn check(&mut self, key: &str, v: f64, ok: bool, expected: &str) {
        self.check_given(key, crate::text::number(v), ok && v.is_finite(), expected);
    }
    /// Checks any setting; `got` shows what was given (strings quoted with [`crate::text::quoted`]).
    pub(super) fn check_given(
        &mut self,
        key: &str,
        got: impl std::fmt::Display,
        ok: bool,
        expected: &str,
    ) {
        if !ok {
            self.errors.push(RangeError {
                key: key.to_string(),
                expected: expected.to_string(),
                got: got.to_string(),
            });
        }
    }
    pub(super) fn positive(&mut self, key: &str, v: f64, what: &str) {
        self.check(key, v, v > 0.0, &format!("a positive {what}"));
    }
    pub(super) fn non_negative(&mut self, key: &str, v: f64, what: &str) {
        self.check(key, v, v >= 0.0, &format!("a non-negative {what}"));
    }
    pub(super) fn unit_interval(&mut self, key: &str, v: f64) {
        self.check(key, v, (0.0..=1.0).contains(&v), "a value in [0, 1]");
    }
}

/// The first non-finite number in a parameter tree, named by its dotted key: checked before
/// the ranges, so that a NaN is reported where it was given, not at a key compared with it.
pub(super) fn non_finite(key: &str, v: &toml::Value) -> Result<(), RangeError> {
    let bad = |got: f64| RangeError {
        key: key.to_string(),
        expected: "a finite number".into(),
        got: crate::text::number(got),
    };
    match v {
        toml::Value::Float(f) if !f.is_finite() => Err(bad(*f)),
        toml::Value::Array(a) => a.iter().try_for_each(|x| non_finite(key, x)),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, x)| {
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            non_finite(&sub, x)
        }),
        _ => Ok(()),
    }
}
