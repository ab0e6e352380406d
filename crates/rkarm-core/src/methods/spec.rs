//! A method as exact data: parsed from a method file (see docs/method-format.md)
//! or from arrays, validated, and with its order *computed* over rooted trees.

use crate::analysis::order::exact::{Checker, ScaledTableau};
use crate::analysis::trees::TreeSet;
use crate::error::{CoreError, Result};
use crate::methods::number::{abs, f64_problem, is_decimal, parse_checked, parse_exact, short};
use num_rational::BigRational;
use num_traits::{One, Zero};
use toml::{Table, Value};

/// Coefficients as written (strings) before any checking.
#[derive(Debug, Clone, Default)]
pub struct TableauText {
    /// Where the method came from (a file path, `"<arrays>"`, ...), for messages.
    pub origin: String,
    pub name: String,
    pub aliases: Vec<String>,
    pub title: String,
    pub source: String,
    pub stages: usize,
    pub claimed_order: usize,
    pub tolerance: Option<String>,
    pub a: Vec<Vec<String>>,
    pub b: Vec<String>,
    pub c: Vec<String>,
    pub embedded: Vec<(usize, Vec<String>)>,
    pub dense: Option<DenseText>,
}

/// A continuous extension as written: b_i(theta) = `sum_j P[i][j] theta^(j+1)`.
#[derive(Debug, Clone, Default)]
pub struct DenseText {
    pub claimed_order: usize,
    pub p: Vec<Vec<String>>,
    pub c_extra: Vec<String>,
    pub a_extra: Vec<Vec<String>>,
    pub source: String,
}

/// One embedded weight vector, with its claimed and computed order.
#[derive(Debug, Clone)]
pub struct Embedded {
    pub claimed_order: usize,
    pub order: usize,
    pub b: Vec<BigRational>,
    pub b_text: Vec<String>,
}

/// A continuous extension, exact.
#[derive(Debug, Clone)]
pub struct Dense {
    pub claimed_order: usize,
    /// The claimed order; `ExactTableau::dense_order` computes it from the
    /// continuous order conditions.
    pub order: usize,
    /// Stage rows of P, including extra stages.
    pub p: Vec<Vec<BigRational>>,
    pub c_extra: Vec<BigRational>,
    /// Full rows (length stages + extras) for the extra stages.
    pub a_extra: Vec<Vec<BigRational>>,
    pub source: String,
}

/// A validated explicit Runge-Kutta method.
#[derive(Debug, Clone)]
pub struct ExactTableau {
    pub origin: String,
    pub name: String,
    pub aliases: Vec<String>,
    pub title: String,
    pub source: String,
    pub stages: usize,
    pub claimed_order: usize,
    /// The order computed from the order conditions.
    pub order: usize,
    /// `None`: every coefficient exact and every condition checked with equality.
    pub tolerance: Option<BigRational>,
    /// Full s x s matrix (zero on and above the diagonal).
    pub a: Vec<Vec<BigRational>>,
    pub b: Vec<BigRational>,
    pub c: Vec<BigRational>,
    pub a_text: Vec<Vec<String>>,
    pub b_text: Vec<String>,
    pub c_text: Vec<String>,
    pub embedded: Vec<Embedded>,
    pub dense: Option<Dense>,
    pub fsal: bool,
    /// No decimal in A, b, c or the embedded weights (a dense table may still
    /// hold decimals).
    pub exact_coefficients: bool,
    /// Problems found in non-strict loading (empty for a valid method).
    pub defects: Vec<String>,
}

/// The largest method file rkarm reads (bytes): Verner 9(8) with its dense
/// output is 41 kB, so this leaves room for any real tableau and keeps a
/// stray multi-gigabyte file from being read whole.
pub const MAX_FILE_BYTES: usize = 4 << 20;

/// The deepest nesting of arrays and inline tables in a method file (a
/// matrix needs 2); beyond it the TOML parser's recursion could exhaust the stack.
pub const MAX_NESTING: usize = 32;

/// Parse a method file's text as TOML, within [`MAX_FILE_BYTES`] and
/// [`MAX_NESTING`]; a syntax error names its line and column.
pub fn parse_table(text: &str, origin: &str) -> Result<Table> {
    if text.len() > MAX_FILE_BYTES {
        return Err(CoreError::file(
            origin,
            "(file)",
            format!(
                "the file has {} bytes, beyond rkarm's limit of {MAX_FILE_BYTES} for a method file; is it the right file?",
                text.len()
            ),
        ));
    }
    if let Some(line) = too_deep(text, MAX_NESTING) {
        return Err(CoreError::file(
            origin,
            "(syntax)",
            format!("line {line}: arrays or inline tables nested more than {MAX_NESTING} deep; a method file needs 2 (a matrix)"),
        ));
    }
    text.parse::<Table>().map_err(|e| CoreError::file(origin, "(syntax)", syntax_message(&e)))
}

/// "not valid TOML: line L, column C: what" from the parser's multi-line report.
fn syntax_message(e: &toml::de::Error) -> String {
    let full = e.to_string();
    match full.lines().next().and_then(|l| l.strip_prefix("TOML parse error at ")) {
        Some(at) => format!("not valid TOML at {}: {}", at.trim(), e.message().trim()),
        None => format!("not valid TOML: {}", full.trim()),
    }
}

/// The line where brackets or braces first nest deeper than `limit` outside
/// strings and comments (a conservative scan, before the recursive parser runs).
fn too_deep(text: &str, limit: usize) -> Option<usize> {
    let bytes = text.as_bytes();
    let (mut depth, mut line, mut i) = (0usize, 1usize, 0usize);
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => line += 1,
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            q @ (b'"' | b'\'') => {
                let triple = bytes[i..].starts_with(if q == b'"' { b"\"\"\"" } else { b"'''" });
                i += if triple { 3 } else { 1 };
                while i < bytes.len() {
                    let closes = if triple { bytes[i..].starts_with(&[q, q, q]) } else { bytes[i] == q };
                    if closes {
                        i += if triple { 3 } else { 1 };
                        break;
                    }
                    match bytes[i] {
                        b'\\' if q == b'"' => i += 1,
                        b'\n' if !triple => break,
                        b'\n' => line += 1,
                        _ => {}
                    }
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > limit {
                    return Some(line);
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// The highest claimed order whose conditions (and the next order's) are checked.
pub const MAX_CHECKED_ORDER: usize = 14;

const KEYS: &[&str] = &[
    "name",
    "family",
    "aliases",
    "title",
    "stages",
    "claimed_order",
    "source",
    "tolerance",
    "c",
    "b",
    "A",
    "embedded",
    "dense",
];

impl TableauText {
    /// Read a method file's text. `origin` names the file in every error.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<TableauText> {
        TableauText::from_table(&parse_table(text, origin)?, origin)
    }

    /// Read a method file already parsed as TOML (see [`parse_table`]).
    pub fn from_table(table: &Table, origin: &str) -> Result<TableauText> {
        let f = Fields { table, origin, prefix: "" };
        f.no_unknown(KEYS)?;
        let embedded = match table.get("embedded") {
            None => vec![],
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let key = format!("embedded[{i}]");
                    let t = item.as_table().ok_or_else(|| CoreError::file(origin, &key, "expected a table"))?;
                    let g = Fields { table: t, origin, prefix: &key };
                    g.no_unknown(&["order", "b", "source"])?;
                    Ok((g.usize("order")?, g.strings("b")?))
                })
                .collect::<Result<Vec<_>>>()?,
            Some(_) => return Err(CoreError::file(origin, "embedded", "expected an array of tables ([[embedded]])")),
        };
        let dense = match table.get("dense") {
            None => None,
            Some(Value::Table(t)) => {
                let g = Fields { table: t, origin, prefix: "dense" };
                g.no_unknown(&["order", "P", "c_extra", "A_extra", "source"])?;
                Some(DenseText {
                    claimed_order: g.usize("order")?,
                    p: g.matrix("P")?,
                    c_extra: g.opt_strings("c_extra")?.unwrap_or_default(),
                    a_extra: g.opt_matrix("A_extra")?.unwrap_or_default(),
                    source: g.opt_str("source")?.unwrap_or_default(),
                })
            }
            Some(_) => return Err(CoreError::file(origin, "dense", "expected a table ([dense])")),
        };
        Ok(TableauText {
            origin: origin.to_string(),
            name: f.str("name")?,
            aliases: f.opt_strings("aliases")?.unwrap_or_default(),
            title: f.opt_str("title")?.unwrap_or_default(),
            source: f.str("source")?,
            stages: f.usize("stages")?,
            claimed_order: f.usize("claimed_order")?,
            tolerance: f.opt_str("tolerance")?,
            a: f.matrix("A")?,
            b: f.strings("b")?,
            c: f.strings("c")?,
            embedded,
            dense,
        })
    }

    /// Check everything and compute the orders. In strict mode an
    /// inconsistency is an error; otherwise it is recorded in `defects`.
    pub fn build(self, strict: bool) -> Result<ExactTableau> {
        self.build_cancellable(strict, &|| false)
    }

    /// [`TableauText::build`], asking `cancel` (once per rooted tree) whether to
    /// stop: the order computation of a high claimed order can take seconds.
    /// A yes gives `CoreError::Interrupted` (its `t` is 0: no time is involved).
    pub fn build_cancellable(self, strict: bool, cancel: &dyn Fn() -> bool) -> Result<ExactTableau> {
        Builder { raw: &self, defects: vec![], strict, cancel }.build()
    }
}

struct Builder<'a> {
    raw: &'a TableauText,
    defects: Vec<String>,
    strict: bool,
    cancel: &'a dyn Fn() -> bool,
}

impl Builder<'_> {
    fn err(&self, key: &str, message: impl Into<String>) -> CoreError {
        CoreError::file(&self.raw.origin, key, message)
    }

    /// An inconsistency: an error when strict, a recorded defect otherwise.
    fn defect(&mut self, key: &str, message: String) -> Result<()> {
        if self.strict {
            return Err(self.err(key, message));
        }
        self.defects.push(format!("{key}: {message}"));
        Ok(())
    }

    /// An exact number (the tolerance, or a coefficient before its f64 check).
    fn number(&self, key: &str, text: &str) -> Result<BigRational> {
        parse_checked(text).map_err(|why| self.err(key, why))
    }

    /// A coefficient the stepper will use as an f64: exact, and neither
    /// overflowing to infinity nor a nonzero value rounding to 0.
    fn coefficient(&self, key: &str, text: &str) -> Result<BigRational> {
        let x = self.number(key, text)?;
        match f64_problem(&x) {
            Some(why) => Err(self.err(key, format!("'{}' {why}", short(text)))),
            None => Ok(x),
        }
    }

    fn vector(&self, key: &str, texts: &[String], len: usize) -> Result<Vec<BigRational>> {
        if texts.len() != len {
            return Err(self.err(key, format!("expected {len} entries (one per stage), found {}", texts.len())));
        }
        texts.iter().enumerate().map(|(i, t)| self.coefficient(&format!("{key}[{i}]"), t)).collect()
    }

    /// Rows of a strictly lower triangular matrix: row i holds i entries
    /// (0-based) or `width` entries with zeros from the diagonal on.
    fn lower(&self, key: &str, rows: &[Vec<String>], first_row: usize, width: usize) -> Result<Vec<Vec<BigRational>>> {
        rows.iter()
            .enumerate()
            .map(|(k, row)| {
                let i = first_row + k;
                let rk = format!("{key}[{k}]");
                if row.len() != i && row.len() != width {
                    return Err(
                        self.err(&rk, format!("expected {i} entries (below the diagonal), found {}", row.len()))
                    );
                }
                let mut full = vec![BigRational::zero(); width];
                for (j, t) in row.iter().enumerate() {
                    let x = self.coefficient(&format!("{rk}[{j}]"), t)?;
                    if j >= i && !x.is_zero() {
                        return Err(self.err(
                            &rk,
                            format!("entry {j} is on or above the diagonal and not zero: the method must be explicit"),
                        ));
                    }
                    full[j] = x;
                }
                Ok(full)
            })
            .collect()
    }

    fn build(mut self) -> Result<ExactTableau> {
        let raw = self.raw;
        let s = raw.stages;
        if s == 0 {
            return Err(self.err("stages", "must be at least 1"));
        }
        if raw.name.trim().is_empty() {
            return Err(self.err("name", "must not be empty"));
        }
        if raw.claimed_order == 0 {
            return Err(self.err("claimed_order", "must be at least 1"));
        }
        let too_high = raw.embedded.iter().map(|e| e.0).chain([raw.claimed_order]).find(|&p| p > MAX_CHECKED_ORDER);
        if let Some(p) = too_high {
            let key = if p == raw.claimed_order { "claimed_order" } else { "embedded.order" };
            return Err(self.err(
                key,
                format!("order {p} is beyond the highest order rkarm checks ({MAX_CHECKED_ORDER}: the trees of order {} already number 87811)", MAX_CHECKED_ORDER + 1),
            ));
        }
        if let Some(d) = raw.dense.as_ref().filter(|d| d.claimed_order > MAX_CHECKED_ORDER) {
            return Err(self.err(
                "dense.order",
                format!("order {} is beyond the highest order rkarm checks ({MAX_CHECKED_ORDER})", d.claimed_order),
            ));
        }
        let tolerance = match &raw.tolerance {
            None => None,
            Some(t) => {
                let x = self.number("tolerance", t)?;
                if x < BigRational::zero() {
                    return Err(self.err("tolerance", "must not be negative"));
                }
                Some(x)
            }
        };
        let any_decimal = raw.a.iter().flatten().chain(&raw.b).chain(&raw.c).any(|t| is_decimal(t));
        if any_decimal && tolerance.is_none() {
            return Err(self.err(
                "tolerance",
                "the coefficients include decimals, so the file must say how closely they satisfy the conditions (e.g. tolerance = \"1e-28\" for 30 digits)",
            ));
        }
        if raw.a.len() != s {
            return Err(self.err("A", format!("expected {s} rows (one per stage), found {}", raw.a.len())));
        }
        let a = self.lower("A", &raw.a, 0, s)?;
        let b = self.vector("b", &raw.b, s)?;
        let c = self.vector("c", &raw.c, s)?;
        let tol = tolerance.clone().unwrap_or_else(BigRational::zero);
        let close = |x: &BigRational, y: &BigRational| abs(&(x - y)) <= tol;

        for i in 0..s {
            let row_sum: BigRational = a[i].iter().sum();
            if !close(&row_sum, &c[i]) {
                self.defect(
                    &format!("A[{i}]"),
                    format!("row sum {} differs from c[{i}] = {}", brief(&row_sum), short(&raw.c[i])),
                )?;
            }
        }
        let b_sum: BigRational = b.iter().sum();
        if !close(&b_sum, &BigRational::one()) {
            self.defect("b", format!("weights sum to {}, not 1", brief(&b_sum)))?;
        }
        let mut embedded_exact = Vec::new();
        for (k, (claimed, texts)) in raw.embedded.iter().enumerate() {
            let key = format!("embedded[{k}].b");
            let bh = self.vector(&key, texts, s)?;
            let diff: BigRational = b.iter().zip(&bh).map(|(x, y)| x - y).sum();
            if !close(&diff, &BigRational::zero()) {
                self.defect(&key, format!("sum(b - b_hat) = {}, not 0", brief(&diff)))?;
            }
            embedded_exact.push((*claimed, bh, texts.clone()));
        }
        let mut dense = match &raw.dense {
            None => None,
            Some(d) => Some(self.dense(d, &b, &c, &a)?),
        };

        let max_claim = embedded_exact
            .iter()
            .map(|e| e.0)
            .chain([raw.claimed_order])
            .chain(dense.as_ref().map(|d| d.claimed_order))
            .max()
            .unwrap();
        let interrupted = || CoreError::Interrupted { t: 0.0 };
        let set = TreeSet::up_to_cancellable(max_claim + 1, self.cancel).ok_or_else(interrupted)?;
        let scaled = ScaledTableau::new(&a);
        let mut checker = Checker::new(&scaled, &set).with_cancel(self.cancel);
        let order = checker.order(&b, &tol);
        let embedded = embedded_exact
            .into_iter()
            .map(|(claimed, bh, texts)| Embedded {
                claimed_order: claimed,
                order: checker.order(&bh, &tol),
                b: bh,
                b_text: texts,
            })
            .collect();
        if checker.cancelled() {
            return Err(interrupted());
        }
        // the dense output's order is computed on request (`ExactTableau::dense_order`):
        // its conditions cost more than the method's own, and the tests check every file
        if let Some(d) = dense.as_mut() {
            d.order = d.claimed_order;
        }
        let fsal = s > 1
            && b[s - 1].is_zero()
            && close(&c[s - 1], &BigRational::one())
            && (0..s - 1).all(|j| close(&a[s - 1][j], &b[j]));
        Ok(ExactTableau {
            origin: raw.origin.clone(),
            name: raw.name.trim().to_string(),
            aliases: raw.aliases.clone(),
            title: raw.title.clone(),
            source: raw.source.clone(),
            stages: s,
            claimed_order: raw.claimed_order,
            order,
            tolerance,
            a,
            b,
            c,
            a_text: full_text(&raw.a, s),
            b_text: raw.b.clone(),
            c_text: raw.c.clone(),
            embedded,
            dense,
            fsal,
            exact_coefficients: !any_decimal && !raw.embedded.iter().flat_map(|e| &e.1).any(|t| is_decimal(t)),
            defects: self.defects,
        })
    }

    fn dense(&mut self, d: &DenseText, b: &[BigRational], c: &[BigRational], _a: &[Vec<BigRational>]) -> Result<Dense> {
        let s = b.len();
        let extra = d.c_extra.len();
        if d.a_extra.len() != extra {
            return Err(self.err(
                "dense.A_extra",
                format!("expected {extra} rows (one per entry of c_extra), found {}", d.a_extra.len()),
            ));
        }
        let c_extra = self.vector("dense.c_extra", &d.c_extra, extra)?;
        let a_extra = self.lower("dense.A_extra", &d.a_extra, s, s + extra)?;
        let tol = self.raw.tolerance.as_deref().and_then(parse_exact).unwrap_or_else(BigRational::zero);
        for (k, row) in a_extra.iter().enumerate() {
            let sum: BigRational = row.iter().sum();
            if abs(&(&sum - &c_extra[k])) > tol {
                self.defect(&format!("dense.A_extra[{k}]"), format!("row sum differs from c_extra[{k}]"))?;
            }
        }
        if d.p.len() != s + extra {
            return Err(self.err(
                "dense.P",
                format!("expected {} rows (stages plus extra stages), found {}", s + extra, d.p.len()),
            ));
        }
        let degree = d.p.first().map(|r| r.len()).unwrap_or(0);
        let mut p = Vec::new();
        for (i, row) in d.p.iter().enumerate() {
            if row.len() != degree {
                return Err(self.err(
                    &format!("dense.P[{i}]"),
                    format!("expected {degree} entries like the first row, found {}", row.len()),
                ));
            }
            p.push(
                row.iter()
                    .enumerate()
                    .map(|(j, t)| self.coefficient(&format!("dense.P[{i}][{j}]"), t))
                    .collect::<Result<Vec<_>>>()?,
            );
        }
        // continuity: b_i(1) = b_i (and 0 for the extra stages)
        for (i, row) in p.iter().enumerate() {
            let at_one: BigRational = row.iter().sum();
            let target = if i < s { b[i].clone() } else { BigRational::zero() };
            if abs(&(&at_one - &target)) > tol {
                self.defect(
                    &format!("dense.P[{i}]"),
                    "b_i(1) differs from b_i: the interpolant does not end at the step's solution".to_string(),
                )?;
            }
        }
        let _ = c;
        Ok(Dense { claimed_order: d.claimed_order, order: 0, p, c_extra, a_extra, source: d.source.clone() })
    }
}

/// An exact value for a message: "p/q" when short, else its f64 value
/// (a sum of 40-digit decimals can have hundreds of digits).
fn brief(x: &BigRational) -> String {
    let exact = crate::methods::number::to_string(x);
    if exact.len() <= 40 {
        exact
    } else {
        format!("{:e} (a ratio of {} digits)", crate::methods::number::to_f64(x), exact.len())
    }
}

/// The start of a long coefficient string, for messages.
fn full_text(rows: &[Vec<String>], s: usize) -> Vec<Vec<String>> {
    rows.iter()
        .map(|r| {
            let mut full: Vec<String> = r.clone();
            full.resize(s, "0".to_string());
            full
        })
        .collect()
}

/// Typed access to the keys of a TOML table, with errors that name the key.
struct Fields<'a> {
    table: &'a Table,
    origin: &'a str,
    prefix: &'a str,
}

impl Fields<'_> {
    fn key(&self, k: &str) -> String {
        if self.prefix.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.prefix)
        }
    }
    fn err(&self, k: &str, m: impl Into<String>) -> CoreError {
        CoreError::file(self.origin, &self.key(k), m)
    }
    fn no_unknown(&self, allowed: &[&str]) -> Result<()> {
        for k in self.table.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(k, format!("unknown key; the keys allowed here are {}", allowed.join(", "))));
            }
        }
        Ok(())
    }
    fn get(&self, k: &str) -> Result<&Value> {
        self.table.get(k).ok_or_else(|| self.err(k, "missing (it is required)"))
    }
    fn str(&self, k: &str) -> Result<String> {
        self.get(k)?.as_str().map(str::to_string).ok_or_else(|| self.err(k, "expected a string"))
    }
    fn opt_str(&self, k: &str) -> Result<Option<String>> {
        if self.table.contains_key(k) {
            self.str(k).map(Some)
        } else {
            Ok(None)
        }
    }
    fn usize(&self, k: &str) -> Result<usize> {
        match self.get(k)? {
            Value::Integer(i) if *i >= 0 => Ok(*i as usize),
            _ => Err(self.err(k, "expected a non-negative integer")),
        }
    }
    fn strings_of(&self, k: &str, v: &Value) -> Result<Vec<String>> {
        let arr = v.as_array().ok_or_else(|| self.err(k, "expected an array of strings"))?;
        arr.iter()
            .enumerate()
            .map(|(i, x)| match x {
                Value::String(s) => Ok(s.clone()),
                Value::Integer(n) => Ok(n.to_string()),
                Value::Float(_) => Err(self.err(&format!("{k}[{i}]"), "write coefficients as strings (\"0.1\", \"1/10\") so that no digit is lost to binary floating point")),
                _ => Err(self.err(&format!("{k}[{i}]"), "expected a string")),
            })
            .collect()
    }
    fn strings(&self, k: &str) -> Result<Vec<String>> {
        let v = self.get(k)?;
        self.strings_of(k, v)
    }
    fn opt_strings(&self, k: &str) -> Result<Option<Vec<String>>> {
        if self.table.contains_key(k) {
            self.strings(k).map(Some)
        } else {
            Ok(None)
        }
    }
    fn matrix(&self, k: &str) -> Result<Vec<Vec<String>>> {
        let arr = self.get(k)?.as_array().ok_or_else(|| self.err(k, "expected an array of rows"))?;
        arr.iter().enumerate().map(|(i, row)| self.strings_of(&format!("{k}[{i}]"), row)).collect()
    }
    fn opt_matrix(&self, k: &str) -> Result<Option<Vec<Vec<String>>>> {
        if self.table.contains_key(k) {
            self.matrix(k).map(Some)
        } else {
            Ok(None)
        }
    }
}

impl ExactTableau {
    /// The order of the dense output computed from the continuous order
    /// conditions (exactly, within the file's tolerance), or None.
    pub fn dense_order(&self) -> Option<usize> {
        let d = self.dense.as_ref()?;
        let set = TreeSet::up_to(d.claimed_order + 1);
        let tol = self.tolerance.clone().unwrap_or_else(BigRational::zero);
        Some(dense_order(&self.a, d, &set, &tol))
    }
}

/// The computed order of a continuous extension over the extended tableau
/// (the method's stages followed by the extra stages).
fn dense_order(a: &[Vec<BigRational>], d: &Dense, set: &TreeSet, tol: &BigRational) -> usize {
    let s = a.len();
    let total = s + d.c_extra.len();
    let mut ext: Vec<Vec<BigRational>> = a
        .iter()
        .map(|row| {
            let mut r = row.clone();
            r.resize(total, BigRational::zero());
            r
        })
        .collect();
    ext.extend(d.a_extra.iter().cloned());
    let scaled = ScaledTableau::new(&ext);
    Checker::new(&scaled, set).dense_order(&d.p, tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RK4: &str = r#"
name = "RK4"
stages = 4
claimed_order = 4
source = "test"
c = ["0", "1/2", "1/2", "1"]
b = ["1/6", "1/3", "1/3", "1/6"]
A = [[], ["1/2"], ["0", "1/2"], ["0", "0", "1"]]
"#;

    #[test]
    fn reads_and_checks_rk4() {
        let m = TableauText::from_toml_str(RK4, "rk4.toml").unwrap().build(true).unwrap();
        assert_eq!(m.order, 4);
        assert!(!m.fsal);
    }

    #[test]
    fn errors_name_the_file_and_the_key() {
        let bad = RK4.replace("\"1/3\", \"1/6\"]", "\"1/3\", \"x\"]");
        let e = TableauText::from_toml_str(&bad, "f.toml").unwrap().build(true).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.toml: key 'b[3]': 'x' is not a number; write an integer (\"3\"), a ratio (\"-35/144\") or a decimal (\"0.25\", \"1.5e-3\")"
        );
        let e = TableauText::from_toml_str(&RK4.replace("stages = 4", "stage = 4"), "g.toml").unwrap_err();
        assert!(e.to_string().starts_with("g.toml: key 'stage': unknown key"), "{e}");
        let e = TableauText::from_toml_str(&RK4.replace("stages = 4\n", ""), "h.toml").unwrap_err();
        assert_eq!(e.to_string(), "h.toml: key 'stages': missing (it is required)");
        let e = TableauText::from_toml_str(&RK4.replace("[\"0\", \"1/2\"]", "[\"1/2\"]"), "i.toml")
            .unwrap()
            .build(true)
            .unwrap_err();
        assert!(e.to_string().starts_with("i.toml: key 'A[2]': expected 2 entries"), "{e}");
    }

    #[test]
    fn non_strict_loading_records_defects() {
        let bad = RK4.replace("[\"0\", \"0\", \"1\"]", "[\"0\", \"0\", \"2\"]");
        let m = TableauText::from_toml_str(&bad, "j.toml").unwrap().build(false).unwrap();
        assert_eq!(m.defects.len(), 1);
        assert!(m.order < 4);
        assert!(TableauText::from_toml_str(&bad, "j.toml").unwrap().build(true).is_err());
    }
}
