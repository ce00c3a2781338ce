//! Row filters for `--where`: a small expression language over result columns.
//!
//! ```text
//! expr  := term ("or" term)*
//! term  := factor ("and" factor)*
//! factor:= "not" factor | "(" expr ")" | column OP value
//! OP    := == | != | < | <= | > | >=
//! column: a name such as speed_kmh or control.csky_ns_per_m, or any name in `backticks`
//! value : a number (1500, 2.5e6, -3) or a "string"
//! ```
//! Numbers compare with numeric columns, strings with text columns (== and != only make sense
//! there, but every operator orders strings). A null cell fails every comparison. A name in
//! backticks is always a column, even `not`, `and` or `or`.
//!
//! Limits: an expression nests at most [`MAX_NESTING`] levels (each `(` and each `not` opens
//! one) and is at most [`MAX_CHARS`] characters long; beyond either it is an error that says
//! how deep or how long it is. Chains of `or` and `and` are kept flat (one node holds all the
//! terms), so the parsed tree is never deeper than the nesting and neither parsing, evaluating
//! nor dropping it can exhaust the stack.

use arrow::array::{Array, AsArray};
use arrow::datatypes::{DataType, Float64Type};
use arrow::record_batch::RecordBatch;

/// [`crate::text::not_a_column`] over the columns of `t`.
pub fn not_a_column(t: &RecordBatch, name: &str, of: &str) -> String {
    let schema = t.schema();
    crate::text::not_a_column(name, schema.fields().iter().map(|f| f.name().as_str()), of)
}

/// Deepest nesting of an expression: each `(` and each `not` opens one level.
pub const MAX_NESTING: usize = 64;

/// Longest expression text, in characters.
pub const MAX_CHARS: usize = 16_384;

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Num(f64),
    Str(String),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

/// A parsed filter.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// Any of the terms holds (two or more terms, in the order written).
    Or(Vec<Expr>),
    /// Every term holds (two or more terms, in the order written).
    And(Vec<Expr>),
    Not(Box<Expr>),
    Cmp(String, Op, Value),
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    /// A bare name: a column, or one of the words `not`, `and`, `or`.
    Word(String),
    /// A name in backticks: always a column.
    Quoted(String),
    Num(f64),
    Str(String),
    Op(Op),
    LParen,
    RParen,
}

fn tokens(text: &str) -> Result<Vec<Token>, String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match c {
            ' ' | '\t' | '\n' | '\r' => i += 1,
            '(' => {
                out.push(Token::LParen);
                i += 1
            }
            ')' => {
                out.push(Token::RParen);
                i += 1
            }
            '"' | '`' => {
                let end = chars[i + 1..]
                    .iter()
                    .position(|&d| d == c)
                    .ok_or_else(|| format!("unclosed {c} at character {}", i + 1))?;
                let s: String = chars[i + 1..i + 1 + end].iter().collect();
                out.push(if c == '"' {
                    Token::Str(s)
                } else {
                    Token::Quoted(s)
                });
                i += end + 2;
            }
            '=' | '!' | '<' | '>' => {
                let two = chars.get(i + 1) == Some(&'=');
                let op = match (c, two) {
                    ('=', true) => Op::Eq,
                    ('!', true) => Op::Ne,
                    ('<', true) => Op::Le,
                    ('>', true) => Op::Ge,
                    ('<', false) => Op::Lt,
                    ('>', false) => Op::Gt,
                    _ => {
                        return Err(format!(
                            "expected ==, !=, <, <=, > or >= at character {}",
                            i + 1
                        ))
                    }
                };
                out.push(Token::Op(op));
                i += if two { 2 } else { 1 };
            }
            c if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' => {
                let start = i;
                i += 1;
                while i < chars.len()
                    && (chars[i].is_ascii_alphanumeric()
                        || chars[i] == '.'
                        || ((chars[i] == '-' || chars[i] == '+')
                            && matches!(chars[i - 1], 'e' | 'E')))
                {
                    i += 1;
                }
                let s: String = chars[start..i].iter().collect();
                let v = s.parse::<f64>().map_err(|_| {
                    format!("expected a number at character {}, got `{s}`", start + 1)
                })?;
                out.push(Token::Num(v));
            }
            c if c.is_ascii_alphabetic() || c == '_' => {
                let start = i;
                while i < chars.len()
                    && (chars[i].is_ascii_alphanumeric() || chars[i] == '_' || chars[i] == '.')
                {
                    i += 1;
                }
                out.push(Token::Word(chars[start..i].iter().collect()));
            }
            _ => return Err(format!("unexpected `{c}` at character {}", i + 1)),
        }
    }
    Ok(out)
}

/// How deep the tokens nest: the most `(` and `not` open at once, without recursion. A `not`
/// closes with the factor after it (a comparison or a parenthesised group), so the open `not`s
/// are counted per parenthesis level. Exact for a well-formed expression; for a malformed one
/// it is a bound the parser may never reach.
fn nesting(tokens: &[Token]) -> usize {
    // Open `not`s at each open parenthesis level, outermost first.
    let mut nots: Vec<usize> = vec![0];
    let (mut open_nots, mut deepest) = (0usize, 0usize);
    // A factor ended at the current level: the `not`s waiting for it close.
    fn close(nots: &mut [usize], open_nots: &mut usize) {
        if let Some(n) = nots.last_mut() {
            *open_nots -= std::mem::take(n);
        }
    }
    for t in tokens {
        match t {
            Token::Word(w) if w == "not" => {
                if let Some(n) = nots.last_mut() {
                    *n += 1;
                }
                open_nots += 1;
            }
            Token::LParen => nots.push(0),
            Token::RParen => {
                if nots.len() > 1 {
                    open_nots -= nots.pop().unwrap_or(0);
                }
                close(&mut nots, &mut open_nots);
            }
            Token::Num(_) | Token::Str(_) => close(&mut nots, &mut open_nots),
            _ => {}
        }
        deepest = deepest.max(nots.len() - 1 + open_nots);
    }
    deepest
}

fn too_deep(depth: Option<usize>) -> String {
    format!(
        "the expression nests {} levels deep (each `(` and each `not` opens one); at most {MAX_NESTING} are allowed",
        depth.map_or(format!("more than {MAX_NESTING}"), |d| d.to_string())
    )
}

struct Parser {
    tokens: Vec<Token>,
    at: usize,
    /// `(` and `not` open around the current position.
    depth: usize,
}

impl Parser {
    fn peek_word(&self, w: &str) -> bool {
        matches!(self.tokens.get(self.at), Some(Token::Word(s)) if s == w)
    }
    /// Enters one level of nesting; past [`MAX_NESTING`] an error (the nesting pre-check
    /// reports well-formed expressions first, with their depth).
    fn enter(&mut self) -> Result<(), String> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(too_deep(None));
        }
        Ok(())
    }
    fn expr(&mut self) -> Result<Expr, String> {
        let mut terms = vec![self.term()?];
        while self.peek_word("or") {
            self.at += 1;
            terms.push(self.term()?);
        }
        Ok(match terms.len() {
            1 => terms.swap_remove(0),
            _ => Expr::Or(terms),
        })
    }
    fn term(&mut self) -> Result<Expr, String> {
        let mut factors = vec![self.factor()?];
        while self.peek_word("and") {
            self.at += 1;
            factors.push(self.factor()?);
        }
        Ok(match factors.len() {
            1 => factors.swap_remove(0),
            _ => Expr::And(factors),
        })
    }
    fn factor(&mut self) -> Result<Expr, String> {
        if self.peek_word("not") {
            self.at += 1;
            self.enter()?;
            let e = Expr::Not(Box::new(self.factor()?));
            self.depth -= 1;
            return Ok(e);
        }
        match self.tokens.get(self.at).cloned() {
            Some(Token::LParen) => {
                self.at += 1;
                self.enter()?;
                let e = self.expr()?;
                if self.tokens.get(self.at) != Some(&Token::RParen) {
                    return Err("expected `)`".into());
                }
                self.at += 1;
                self.depth -= 1;
                Ok(e)
            }
            Some(Token::Word(name) | Token::Quoted(name)) => {
                self.at += 1;
                let op = match self.tokens.get(self.at) {
                    Some(Token::Op(op)) => *op,
                    _ => return Err(format!("expected a comparison after `{name}`")),
                };
                self.at += 1;
                let value = match self.tokens.get(self.at).cloned() {
                    Some(Token::Num(v)) => Value::Num(v),
                    Some(Token::Str(s)) => Value::Str(s),
                    _ => {
                        return Err(format!(
                            "expected a number or a \"string\" to compare `{name}` with"
                        ))
                    }
                };
                self.at += 1;
                Ok(Expr::Cmp(name, op, value))
            }
            _ => Err("expected a column name, `not` or `(`".into()),
        }
    }
}

impl Expr {
    /// Parses a filter; the error says what was expected where, or how far the expression
    /// exceeds [`MAX_NESTING`] or [`MAX_CHARS`].
    pub fn parse(text: &str) -> Result<Expr, String> {
        let tokens = tokens(text)?;
        let depth = nesting(&tokens);
        if depth > MAX_NESTING {
            return Err(too_deep(Some(depth)));
        }
        let chars = text.chars().count();
        if chars > MAX_CHARS {
            return Err(format!(
                "the expression is {chars} characters long; at most {MAX_CHARS} are allowed"
            ));
        }
        let mut p = Parser {
            tokens,
            at: 0,
            depth: 0,
        };
        let e = p.expr()?;
        if p.at != p.tokens.len() {
            return Err(format!(
                "unexpected {:?} after a complete expression",
                p.tokens[p.at]
            ));
        }
        Ok(e)
    }

    /// The columns the filter reads.
    pub fn columns(&self) -> Vec<String> {
        match self {
            Expr::Or(terms) | Expr::And(terms) => terms.iter().flat_map(Expr::columns).collect(),
            Expr::Not(a) => a.columns(),
            Expr::Cmp(name, _, _) => vec![name.clone()],
        }
    }

    /// The rows of `t` that pass.
    pub fn apply(&self, t: &RecordBatch) -> Result<RecordBatch, String> {
        let keep = arrow::array::BooleanArray::from(self.rows(t)?);
        arrow::compute::filter_record_batch(t, &keep).map_err(|e| e.to_string())
    }

    /// By how much each row of `t` fails the filter read as a constraint (0 where it holds),
    /// for Deb's constrained domination: a numeric comparison `column OP v` that fails by
    /// |x − v| counts |x − v| / |v| (/ 1 for v = 0), at least f64::EPSILON; a failed text
    /// comparison or `not` counts 1; `and` sums its terms' amounts, `or` takes the least; a
    /// null or NaN cell fails by infinity.
    pub fn violation(&self, t: &RecordBatch) -> Result<Vec<f64>, String> {
        let passes = self.rows(t)?;
        let amounts = match self {
            Expr::Or(terms) | Expr::And(terms) => {
                let each = terms
                    .iter()
                    .map(|e| e.violation(t))
                    .collect::<Result<Vec<_>, String>>()?;
                let or = matches!(self, Expr::Or(_));
                (0..t.num_rows())
                    .map(|i| {
                        let v = each.iter().map(|e| e[i]);
                        if or {
                            v.fold(f64::INFINITY, f64::min)
                        } else {
                            v.sum()
                        }
                    })
                    .collect()
            }
            Expr::Not(_) => vec![1.0; t.num_rows()],
            Expr::Cmp(name, _, Value::Num(v)) => {
                let c = t
                    .column_by_name(name)
                    .ok_or_else(|| not_a_column(t, name, "the dataset"))?;
                let x = arrow::compute::cast(c, &DataType::Float64).map_err(|e| e.to_string())?;
                let x = x.as_primitive::<Float64Type>();
                let scale = if *v == 0.0 { 1.0 } else { v.abs() };
                (0..t.num_rows())
                    .map(|i| {
                        let d = (x.value(i) - v).abs() / scale;
                        if x.is_null(i) || d.is_nan() {
                            f64::INFINITY
                        } else {
                            d.max(f64::EPSILON)
                        }
                    })
                    .collect()
            }
            Expr::Cmp(..) => vec![1.0; t.num_rows()],
        };
        Ok(passes
            .iter()
            .zip(amounts)
            .map(|(&p, a)| if p { 0.0 } else { a })
            .collect())
    }

    /// Which rows of `t` pass; an unknown column or a number compared with text (or the other
    /// way) is an error naming the column. Every term is evaluated, so such an error is
    /// reported wherever it sits.
    pub fn rows(&self, t: &RecordBatch) -> Result<Vec<bool>, String> {
        Ok(match self {
            Expr::Or(terms) => {
                let mut acc = vec![false; t.num_rows()];
                for e in terms {
                    for (a, r) in acc.iter_mut().zip(e.rows(t)?) {
                        *a |= r;
                    }
                }
                acc
            }
            Expr::And(terms) => {
                let mut acc = vec![true; t.num_rows()];
                for e in terms {
                    for (a, r) in acc.iter_mut().zip(e.rows(t)?) {
                        *a &= r;
                    }
                }
                acc
            }
            Expr::Not(a) => a.rows(t)?.iter().map(|p| !p).collect(),
            Expr::Cmp(name, op, value) => {
                let c = t
                    .column_by_name(name)
                    .ok_or_else(|| not_a_column(t, name, "the dataset"))?;
                let test = |o: std::cmp::Ordering| match op {
                    Op::Eq => o.is_eq(),
                    Op::Ne => o.is_ne(),
                    Op::Lt => o.is_lt(),
                    Op::Le => o.is_le(),
                    Op::Gt => o.is_gt(),
                    Op::Ge => o.is_ge(),
                };
                match (value, c.data_type()) {
                    (Value::Num(v), t_) if super::summary::is_number_type(t_) => (0..t.num_rows())
                        .map(|i| {
                            super::summary::number_at(c.as_ref(), i)
                                .and_then(|x| x.partial_cmp(v))
                                .is_some_and(test)
                        })
                        .collect(),
                    (Value::Str(v), DataType::Utf8) => {
                        let s = c.as_string::<i32>();
                        (0..t.num_rows())
                            .map(|i| s.is_valid(i) && test(s.value(i).cmp(v.as_str())))
                            .collect()
                    }
                    (Value::Num(_), _) => {
                        return Err(format!("`{name}` holds text; compare it with a \"string\""))
                    }
                    (Value::Str(_), _) => {
                        return Err(format!("`{name}` holds numbers; compare it with a number"))
                    }
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow::array::{Float64Array, StringArray};
    use arrow::datatypes::{Field, Schema};
    use std::sync::Arc;

    fn batch() -> RecordBatch {
        let schema = Arc::new(Schema::new(vec![
            Field::new("a", DataType::Float64, true),
            Field::new("s", DataType::Utf8, true),
        ]));
        RecordBatch::try_new(
            schema,
            vec![
                Arc::new(Float64Array::from(vec![Some(0.0), Some(1.0), None])),
                Arc::new(StringArray::from(vec!["x", "y", "z"])),
            ],
        )
        .unwrap()
    }

    /// `n` levels: `(` and `not` alternating around one comparison.
    fn nested(n: usize) -> String {
        let open: String = (0..n)
            .map(|i| if i % 2 == 0 { "(" } else { "not " })
            .collect();
        let close = ")".repeat(n.div_ceil(2));
        format!("{open}a == 1{close}")
    }

    #[test]
    fn nesting_up_to_the_limit_parses_and_one_more_level_is_an_error_with_the_depth() {
        let e = Expr::parse(&nested(MAX_NESTING)).unwrap();
        // An even number of `not`s: the rows where a == 1.
        assert_eq!(e.rows(&batch()).unwrap(), [false, true, false]);
        let m = Expr::parse(&nested(MAX_NESTING + 1)).unwrap_err();
        assert!(
            m.contains(&format!("nests {} levels", MAX_NESTING + 1))
                && m.contains(&format!("at most {MAX_NESTING}")),
            "{m}"
        );
    }

    #[test]
    fn thirty_thousand_parentheses_or_twenty_five_thousand_nots_are_errors_not_overflows() {
        let parens = format!("{}a == 1{}", "(".repeat(30_000), ")".repeat(30_000));
        let m = Expr::parse(&parens).unwrap_err();
        assert!(
            m.contains("nests 30000 levels") && m.contains("at most 64"),
            "{m}"
        );
        // Unbalanced: still the depth, not a stack overflow.
        let m = Expr::parse(&"(".repeat(30_000)).unwrap_err();
        assert!(m.contains("nests 30000 levels"), "{m}");
        let nots = format!("{}a == 1", "not ".repeat(25_000));
        let m = Expr::parse(&nots).unwrap_err();
        assert!(m.contains("nests 25000 levels"), "{m}");
        let m = Expr::parse(&"not ".repeat(25_000)).unwrap_err();
        assert!(m.contains("nests 25000 levels"), "{m}");
    }

    #[test]
    fn the_nesting_count_follows_the_grammar() {
        let depth = |s: &str| nesting(&tokens(s).unwrap());
        assert_eq!(depth("a == 1"), 0);
        assert_eq!(depth("not a == 1 and not a == 2 or not (a == 3)"), 2);
        assert_eq!(depth("not not (not a == 1) and (a < 2)"), 4);
        assert_eq!(depth("((a < 1) or (b > 2)) and ((((c == 3))))"), 4);
        assert_eq!(depth("not (not (a < 1 or not b > 2))"), 5);
    }

    #[test]
    fn text_longer_than_the_limit_is_an_error_with_its_length() {
        let long = vec!["a == 1"; 10_000].join(" or ");
        let m = Expr::parse(&long).unwrap_err();
        assert!(
            m.contains(&format!("{} characters long", long.len()))
                && m.contains(&format!("at most {MAX_CHARS}")),
            "{m}"
        );
    }

    #[test]
    fn long_chains_are_flat_and_evaluate_on_a_small_stack() {
        // Nearly as many terms as the length limit allows: `a0 < -1 or a1 > 0 or a2 > 1 ...`.
        const N: usize = 1300;
        let term = |i: usize| (i % 3, i.is_multiple_of(7), (i % 5) as f64 - 1.0);
        let text = (0..N)
            .map(|i| {
                let (c, less, v) = term(i);
                format!("a{c} {} {v}", if less { "<" } else { ">" })
            })
            .collect::<Vec<_>>()
            .join(" or ");
        assert!(text.len() <= MAX_CHARS);
        let t = batch();
        let t = RecordBatch::try_from_iter((0..3).map(|i| (format!("a{i}"), t.column(0).clone())))
            .unwrap();
        // A left-deep tree of 1300 nodes recurses 1300 frames deep to evaluate, print and
        // drop; a flat one a few. 64 KiB of stack is far too little for the former.
        let rows = std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || {
                let e = Expr::parse(&text).unwrap();
                let Expr::Or(terms) = &e else {
                    panic!("an `or` chain parses to one Or node")
                };
                assert_eq!(terms.len(), N);
                assert_eq!(e.columns().len(), N);
                let rows = e.rows(&t).unwrap();
                let _ = format!("{e:?}");
                let copy = e.clone();
                assert_eq!(copy, e);
                rows
            })
            .unwrap()
            .join()
            .unwrap();
        let want: Vec<bool> = [Some(0.0), Some(1.0), None]
            .iter()
            .map(|x| {
                x.is_some_and(|x| {
                    (0..N).any(|i| {
                        let (_, less, v) = term(i);
                        if less {
                            x < v
                        } else {
                            x > v
                        }
                    })
                })
            })
            .collect();
        assert_eq!(rows, want);
        assert_eq!(want, [true, true, false]);
        let and = Expr::parse(&vec!["a > -1"; N].join(" and ")).unwrap();
        assert!(matches!(&and, Expr::And(f) if f.len() == N));
        assert_eq!(and.rows(&batch()).unwrap(), [true, true, false]);
    }

    #[test]
    fn mixed_chains_keep_precedence_and_report_errors_from_any_term() {
        let e = Expr::parse(r#"a == 0 or a == 1 and s == "x""#).unwrap();
        assert_eq!(e.rows(&batch()).unwrap(), [true, false, false]);
        let e = Expr::parse(r#"a == 0 or a == 1 or nope == 2"#).unwrap();
        assert!(e.rows(&batch()).unwrap_err().contains("`nope`"));
        // A backticked name is a column even when it is a keyword.
        let e = Expr::parse("`not` == 1 or `and` < 2").unwrap();
        assert_eq!(e.columns(), ["not", "and"]);
    }

    #[test]
    fn an_unknown_column_is_named_with_the_columns_near_it() {
        let t = batch();
        let e = |text: &str| Expr::parse(text).unwrap().rows(&t).unwrap_err();
        assert_eq!(
            e("A == 1"),
            "`A` is not a column of the dataset; did you mean `a`?"
        );
        assert_eq!(e("b == 1"), "`b` is not a column of the dataset");
        assert_eq!(
            e("a == 1 or S == \"x\""),
            "`S` is not a column of the dataset; did you mean `s`?"
        );
    }

    #[test]
    fn a_failed_constraint_counts_by_how_far_it_fails() {
        let t = batch();
        let a = |text: &str| Expr::parse(text).unwrap().violation(&t).unwrap();
        let rows = Expr::parse("a < 0.5").unwrap().rows(&t).unwrap();
        let v = a("a < 0.5");
        assert_eq!(v[1], 1.0, "1 fails a < 0.5 by 0.5, a relative 1");
        for (i, (&pass, &x)) in rows.iter().zip(&v).enumerate() {
            assert_eq!(pass, x == 0.0, "row {i}");
        }
        let column = t.column(0).as_primitive::<Float64Type>().clone();
        for (i, &x) in v.iter().enumerate() {
            if column.is_null(i) {
                assert_eq!(x, f64::INFINITY);
            } else if column.value(i) >= 0.5 {
                assert_eq!(x, ((column.value(i) - 0.5) / 0.5).max(f64::EPSILON));
            }
        }
        // `and` adds, `or` takes the least, text and `not` count one.
        let and = a("a < 0.5 and a > 0.5");
        let or = a("a < 0.5 or a > 0.5");
        let (lt, gt) = (a("a < 0.5"), a("a > 0.5"));
        for i in 0..t.num_rows() {
            assert_eq!(and[i], lt[i] + gt[i]);
            assert_eq!(or[i], lt[i].min(gt[i]));
        }
        assert!(a("s == \"no such text\"")
            .iter()
            .all(|&x| x == 1.0 || x == 0.0));
        assert!(a("not a < 1e300").iter().all(|&x| x == 1.0 || x == 0.0));
        // A comparison with zero is scaled by one.
        let z = a("a <= 0");
        for (i, &x) in z.iter().enumerate() {
            if column.is_valid(i) && column.value(i) > 0.0 {
                assert_eq!(x, column.value(i).max(f64::EPSILON));
            }
        }
    }
}
