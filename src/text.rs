//! Untrusted text (names and values from study files, the contents of profiles) made safe to
//! print on a terminal: nothing that could move the cursor, recolour, retitle or reorder it.

use std::borrow::Cow;
use std::fmt::Write;

/// Most characters of a quoted excerpt ([`excerpt`]).
pub const EXCERPT_CHARS: usize = 40;

/// Whether printing `c` raw could drive or deceive a terminal: the C0 controls (ESC among them)
/// but newline and tab, DEL, the C1 controls, and the bidirectional marks, embeddings,
/// overrides and isolates.
fn is_unsafe(c: char) -> bool {
    (c.is_control() && c != '\n' && c != '\t')
        || matches!(
            c,
            '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
        )
}

fn push_escaped(out: &mut String, c: char) {
    let _ = write!(out, "\\u{{{:x}}}", c as u32);
}

/// `text` with every unsafe character written as `\u{…}` (ESC as `\u{1b}`); newlines, tabs and
/// ordinary Unicode kept, so multi-line messages stay multi-line.
pub fn terminal_safe(text: &str) -> Cow<'_, str> {
    if !text.chars().any(is_unsafe) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if is_unsafe(c) {
            push_escaped(&mut out, c);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// The first [`EXCERPT_CHARS`] characters of `bytes` on one line, for an error to quote: bytes
/// that are not UTF-8 as `\xNN`, newline, tab, carriage return, backslash and `"` as `\n`,
/// `\t`, `\r`, `\\`, `\"`, other unsafe characters as `\u{…}`; `…` ends a cut excerpt.
pub fn excerpt(bytes: &[u8]) -> String {
    let mut out = String::new();
    let mut chars = 0;
    for chunk in bytes.utf8_chunks() {
        let invalid = chunk.invalid().iter().map(|&b| Err(b));
        for c in chunk.valid().chars().map(Ok).chain(invalid) {
            if chars == EXCERPT_CHARS {
                out.push('…');
                return out;
            }
            chars += 1;
            match c {
                Ok('\n') => out.push_str("\\n"),
                Ok('\t') => out.push_str("\\t"),
                Ok('\r') => out.push_str("\\r"),
                Ok('\\') => out.push_str("\\\\"),
                Ok('"') => out.push_str("\\\""),
                Ok(c) if is_unsafe(c) => push_escaped(&mut out, c),
                Ok(c) => out.push(c),
                Err(b) => {
                    let _ = write!(out, "\\x{b:02x}");
                }
            }
        }
    }
    out
}

/// `text` as an error quotes a value it was given: [`excerpt`] in double quotes.
pub fn quoted(text: &str) -> String {
    format!("\"{}\"", excerpt(text.as_bytes()))
}

/// `bytes` as UTF-8 text; else where they stop being UTF-8, as an error that quotes an excerpt.
pub fn utf8(bytes: Vec<u8>) -> Result<String, String> {
    String::from_utf8(bytes).map_err(|e| {
        let (bytes, at) = (e.as_bytes(), e.utf8_error().valid_up_to());
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        format!(
            "line {line}: expected UTF-8 text, got `{}`",
            excerpt(&bytes[at..])
        )
    })
}

/// A number for a message: as Rust writes it for ordinary magnitudes, in scientific notation
/// for very large or small ones (`1e300`, not three hundred digits).
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x != 0.0 && x.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Numbers in scientific notation with `digits` decimals, comma-separated; `-` for none.
pub fn scientific(values: &[f64], digits: usize) -> String {
    if values.is_empty() {
        return "-".into();
    }
    values
        .iter()
        .map(|v| format!("{v:.digits$e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Edit distance of `a` and `b` in characters: each insertion, deletion, substitution and swap
/// of two adjacent characters counts one (optimal string alignment).
fn distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    // The distances of a's prefixes of length i - 2 and i - 1 to each prefix of b.
    let mut before: Vec<usize> = Vec::new();
    let mut last: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut row = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let substitute = last[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            row[j] = substitute.min(last[j] + 1).min(row[j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                row[j] = row[j].min(before[j - 2] + 1);
            }
        }
        before = std::mem::replace(&mut last, row);
    }
    last[b.len()]
}

/// The [`distance`] of `a` to `b` when it is at most `limit` (counted only when the lengths
/// allow it).
fn near(a: &str, b: &str, limit: usize) -> Option<usize> {
    (a.chars().count().abs_diff(b.chars().count()) <= limit)
        .then(|| distance(a, b))
        .filter(|&d| d <= limit)
}

/// The last dotted segment of `path`.
fn last_segment(path: &str) -> &str {
    path.rsplit_once('.').map_or(path, |(_, last)| last)
}

/// A hint for an error about `name`, which is none of `candidates`: "did you mean `x`?" naming
/// the nearest candidates (ties, up to three: "`x` or `y`"), ignoring case. A candidate is near
/// when its whole name is a few edits ([`distance`]) from `name`, or else its last dotted
/// segment from `name`'s (`precharge_pa` or `control.precharge_pa` for
/// `suspension.precharge_pa`): at most a third as many edits as `name`'s last segment has
/// characters, at least 2 but fewer than half, so that a shared table (`control.`) alone makes
/// no match nor does `mean` for `max`. `None` when no candidate is near.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let name_lower = name.to_lowercase();
    let n = last_segment(&name_lower).chars().count();
    let limit = (n / 3).max(2).min(n.saturating_sub(1) / 2);
    let (mut best, mut best_score) = (Vec::new(), usize::MAX);
    for c in candidates.into_iter().filter(|&c| c != name) {
        let lower = c.to_lowercase();
        // A whole-name match ranks before a last-segment match of the same distance.
        let whole = near(&name_lower, &lower, limit).map(|d| 2 * d);
        let segment = near(last_segment(&name_lower), last_segment(&lower), limit);
        match whole.into_iter().chain(segment.map(|d| 2 * d + 1)).min() {
            Some(s) if s < best_score => (best, best_score) = (vec![c], s),
            Some(s) if s == best_score && !best.contains(&c) => best.push(c),
            _ => {}
        }
    }
    let quoted: Vec<String> = best.iter().take(3).map(|c| format!("`{c}`")).collect();
    let (last, others) = quoted.split_last()?;
    Some(if others.is_empty() {
        format!("did you mean {last}?")
    } else {
        format!("did you mean {} or {last}?", others.join(", "))
    })
}

/// [`did_you_mean`] as the end of a message: "; did you mean `x`?", or nothing.
pub fn hint<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    did_you_mean(name, candidates).map_or(String::new(), |h| format!("; {h}"))
}

/// "`name` is not a column of {of}", with the `columns` it may have meant.
pub fn not_a_column<'a>(
    name: &str,
    columns: impl IntoIterator<Item = &'a str>,
    of: &str,
) -> String {
    format!(
        "`{}` is not a column of {of}{}",
        terminal_safe(name),
        hint(name, columns)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_count_edits_and_swaps() {
        assert_eq!(distance("", ""), 0);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("precharge_pa", "prechrage_pa"), 1);
        assert_eq!(distance("ab", "ba"), 1);
        assert_eq!(distance("café", "cafe"), 1);
    }

    #[test]
    fn a_near_name_is_suggested_and_a_far_one_is_not() {
        let params = [
            "suspension.precharge_pa",
            "suspension.gas_volume_m3",
            "control.csky_ns_per_m",
            "control.law",
            "speed_kmh",
            "simulation.speed_kmh",
        ];
        let hint = |name| did_you_mean(name, params);
        let precharge = Some("did you mean `suspension.precharge_pa`?".to_string());
        assert_eq!(hint("suspension.prechrage_pa"), precharge);
        assert_eq!(hint("Suspension.Precharge_Pa"), precharge);
        assert_eq!(hint("precharge_pa"), precharge);
        assert_eq!(hint("control.precharge_pa"), precharge);
        // A shared table alone is not near (`control.law`).
        assert_eq!(hint("control.csky"), None);
        assert_eq!(hint("vehicle.sprung_mass_kg"), None);
        assert_eq!(hint("x"), None);
        assert_eq!(did_you_mean("avg", ["max", "mean"]), None);
        assert_eq!(did_you_mean("mean", ["min", "max"]), None);
        assert_eq!(
            did_you_mean("stdev", ["mean", "std"]).as_deref(),
            Some("did you mean `std`?")
        );
        assert_eq!(hint(""), None);
        // The whole name before a last segment alone.
        assert_eq!(
            hint("speed_kph").as_deref(),
            Some("did you mean `speed_kmh`?")
        );
        assert_eq!(
            did_you_mean("rms_m", ["a.rms_m", "b.rms_m", "a.rms_m"]).as_deref(),
            Some("did you mean `a.rms_m` or `b.rms_m`?")
        );
        assert_eq!(
            did_you_mean("x", ["a.x", "b.x", "c.x", "d.x"]).as_deref(),
            Some("did you mean `a.x`, `b.x` or `c.x`?")
        );
    }

    #[test]
    fn numbers_read_as_written_and_extremes_in_scientific_notation() {
        assert_eq!(number(4100.0), "4100");
        assert_eq!(number(0.0005), "0.0005");
        assert_eq!(number(-1e300), "-1e300");
        assert_eq!(number(2.5e-9), "2.5e-9");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn controls_and_bidi_overrides_are_escaped_unicode_and_newlines_kept() {
        assert_eq!(
            terminal_safe("a\u{1b}[31mb\u{7f}\u{9b}c\u{202e}d\r\ne\tf é 道"),
            "a\\u{1b}[31mb\\u{7f}\\u{9b}c\\u{202e}d\\u{d}\ne\tf é 道"
        );
        assert!(matches!(terminal_safe("plain\ntext"), Cow::Borrowed(_)));
    }

    #[test]
    fn an_excerpt_is_short_one_line_and_shows_bad_bytes() {
        assert_eq!(
            excerpt(b"x_m\tz\n\x1b\xff\"\\"),
            "x_m\\tz\\n\\u{1b}\\xff\\\"\\\\"
        );
        let long = "é".repeat(100);
        let e = excerpt(long.as_bytes());
        assert_eq!(e.chars().count(), EXCERPT_CHARS + 1);
        assert!(e.ends_with('…'));
        assert_eq!(excerpt(&[b'a'; EXCERPT_CHARS]), "a".repeat(EXCERPT_CHARS));
        assert_eq!(quoted("Z"), "\"Z\"");
        assert_eq!(
            utf8(b"a\nb\n\x1b\xfe".to_vec()).unwrap_err(),
            "line 3: expected UTF-8 text, got `\\xfe`"
        );
    }
}
