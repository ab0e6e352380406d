//! Method files of the special families (`family = "nonlinear-mean"` or
//! `"limiting"`), parsed with errors that name the file and the key.

use super::limiting::LimitingScheme;
use super::means::{Mean, MeanScheme};
use crate::analysis::order::exact::{Checker, ScaledTableau};
use crate::analysis::trees::TreeSet;
use crate::error::{CoreError, Result};
use crate::methods::number::{abs, f64_problem, is_decimal, parse_checked, to_f64};
use crate::methods::spec::MAX_CHECKED_ORDER;
use num_rational::BigRational;
use num_traits::{One, Zero};
use toml::{Table, Value};

/// A nonlinear-mean RK4 method, exactly.
#[derive(Debug, Clone)]
pub struct MeanSpec {
    pub origin: String,
    pub name: String,
    pub aliases: Vec<String>,
    pub title: String,
    pub source: String,
    pub mean: Mean,
    pub a: Vec<BigRational>,
    pub a_text: Vec<String>,
    pub claimed_order: usize,
    /// The order measured by the fitted slopes recorded in the file, if any.
    pub measured_order: Option<usize>,
    pub scheme: MeanScheme,
}

/// A limiting formula, exactly, with its order computed over rooted trees.
#[derive(Debug, Clone)]
pub struct LimitingSpec {
    pub origin: String,
    pub name: String,
    pub aliases: Vec<String>,
    pub title: String,
    pub source: String,
    pub claimed_order: usize,
    pub order: usize,
    pub tolerance: Option<BigRational>,
    pub c: Vec<BigRational>,
    /// Full m x m matrix over the f-stages.
    pub a: Vec<Vec<BigRational>>,
    pub alpha: Vec<BigRational>,
    pub b: Vec<BigRational>,
    pub beta2: BigRational,
    pub scheme: LimitingScheme,
}

struct Keys<'a> {
    t: &'a Table,
    origin: &'a str,
}

impl Keys<'_> {
    fn err(&self, key: &str, m: impl Into<String>) -> CoreError {
        CoreError::file(self.origin, key, m)
    }
    fn only(&self, allowed: &[&str]) -> Result<()> {
        match self.t.keys().find(|k| !allowed.contains(&k.as_str())) {
            Some(k) => Err(self.err(k, format!("unknown key; the keys allowed here are {}", allowed.join(", ")))),
            None => Ok(()),
        }
    }
    fn str(&self, k: &str) -> Result<String> {
        match self.t.get(k) {
            Some(Value::String(s)) => Ok(s.clone()),
            Some(_) => Err(self.err(k, "expected a string")),
            None => Err(self.err(k, "missing (it is required)")),
        }
    }
    fn opt_str(&self, k: &str) -> Result<Option<String>> {
        if self.t.contains_key(k) {
            self.str(k).map(Some)
        } else {
            Ok(None)
        }
    }
    fn int(&self, k: &str) -> Result<usize> {
        match self.t.get(k) {
            Some(Value::Integer(i)) if *i >= 0 => Ok(*i as usize),
            Some(_) => Err(self.err(k, "expected a non-negative integer")),
            None => Err(self.err(k, "missing (it is required)")),
        }
    }
    fn number(&self, k: &str, v: &Value) -> Result<(BigRational, String)> {
        let text = match v {
            Value::String(s) => s.clone(),
            Value::Integer(i) => i.to_string(),
            Value::Float(_) => return Err(self.err(k, "write coefficients as strings (\"0.1\", \"1/10\")")),
            _ => return Err(self.err(k, "expected a number as a string")),
        };
        let x = parse_checked(&text).map_err(|why| self.err(k, why))?;
        if let Some(why) = f64_problem(&x) {
            return Err(self.err(k, format!("'{text}' {why}")));
        }
        Ok((x, text))
    }
    fn numbers(&self, k: &str) -> Result<Vec<(BigRational, String)>> {
        let arr = self.t.get(k).ok_or_else(|| self.err(k, "missing (it is required)"))?;
        let arr = arr.as_array().ok_or_else(|| self.err(k, "expected an array"))?;
        arr.iter().enumerate().map(|(i, v)| self.number(&format!("{k}[{i}]"), v)).collect()
    }
    fn aliases(&self) -> Result<Vec<String>> {
        match self.t.get("aliases") {
            None => Ok(vec![]),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| v.as_str().map(str::to_string).ok_or_else(|| self.err("aliases", "expected strings")))
                .collect(),
            Some(_) => Err(self.err("aliases", "expected an array of strings")),
        }
    }
}

/// The families a method file may declare.
pub const FAMILIES: &[&str] = &["explicit", "nonlinear-mean", "limiting"];

/// The family a method file declares, or an error naming the key when it is
/// not a string or not one of [`FAMILIES`].
pub fn checked_family<'t>(table: &'t Table, origin: &str) -> Result<&'t str> {
    match table.get("family") {
        None => Ok("explicit"),
        Some(Value::String(f)) if FAMILIES.contains(&f.as_str()) => Ok(f),
        Some(Value::String(f)) => Err(CoreError::file(
            origin,
            "family",
            format!(
                "'{f}' is not a family rkarm knows; write one of {} (or leave the key out: explicit)",
                FAMILIES.join(", ")
            ),
        )),
        Some(_) => Err(CoreError::file(origin, "family", format!("expected a string, one of {}", FAMILIES.join(", ")))),
    }
}

pub fn parse_mean(table: &Table, origin: &str) -> Result<MeanSpec> {
    let k = Keys { t: table, origin };
    k.only(&[
        "name",
        "aliases",
        "title",
        "family",
        "mean",
        "claimed_order",
        "measured",
        "a",
        "source",
        "tolerance",
        "notes",
    ])?;
    let mean_name = k.str("mean")?;
    let mean: Mean =
        mean_name.parse().map_err(|_| k.err("mean", format!("'{mean_name}' is not one of {}", Mean::NAMES)))?;
    let a = k.numbers("a")?;
    if a.len() != 6 {
        return Err(k.err("a", format!("expected the six coefficients a1..a6, found {}", a.len())));
    }
    let measured_order = table
        .get("measured")
        .and_then(Value::as_table)
        .and_then(|m| m.values().filter_map(Value::as_integer).min().map(|x| x.max(0) as usize));
    let claimed_order = k.int("claimed_order")?;
    let name = k.str("name")?;
    let fa: Vec<f64> =
        a.iter().map(|(x, t)| if is_decimal(t) { t.parse().unwrap_or(to_f64(x)) } else { to_f64(x) }).collect();
    let order = measured_order.unwrap_or(claimed_order).max(1);
    let scheme = MeanScheme::new(&name, mean, [fa[0], fa[1], fa[2], fa[3], fa[4], fa[5]], order)?;
    Ok(MeanSpec {
        origin: origin.to_string(),
        aliases: k.aliases()?,
        title: k.opt_str("title")?.unwrap_or_default(),
        source: k.str("source")?,
        mean,
        a_text: a.iter().map(|x| x.1.clone()).collect(),
        a: a.into_iter().map(|x| x.0).collect(),
        claimed_order,
        measured_order,
        name,
        scheme,
    })
}

pub fn parse_limiting(table: &Table, origin: &str) -> Result<LimitingSpec> {
    let k = Keys { t: table, origin };
    k.only(&[
        "name",
        "aliases",
        "title",
        "family",
        "stages",
        "claimed_order",
        "source",
        "tolerance",
        "c",
        "A",
        "alpha",
        "b",
        "beta2",
        "notes",
    ])?;
    let c = k.numbers("c")?;
    let m = c.len();
    if m < 1 {
        return Err(k.err("c", "needs at least the first stage"));
    }
    if let Some(Value::Integer(s)) = table.get("stages") {
        if *s as usize != m + 1 {
            return Err(k.err("stages", format!("{s} stages, but c lists {m} f-stages: a limiting formula with m f-stages has m + 1 stages (y'' counts as one)")));
        }
    }
    let rows = table.get("A").and_then(Value::as_array).ok_or_else(|| k.err("A", "missing or not an array of rows"))?;
    if rows.len() != m {
        return Err(k.err("A", format!("expected {m} rows (one per f-stage), found {}", rows.len())));
    }
    let mut a = vec![vec![BigRational::zero(); m]; m];
    for (i, row) in rows.iter().enumerate() {
        let key = format!("A[{i}]");
        let row = row.as_array().ok_or_else(|| k.err(&key, "expected an array"))?;
        if row.len() != i && row.len() != m {
            return Err(k.err(&key, format!("expected {i} entries (below the diagonal), found {}", row.len())));
        }
        for (j, v) in row.iter().enumerate() {
            let (x, _) = k.number(&format!("{key}[{j}]"), v)?;
            if j >= i && !x.is_zero() {
                return Err(k.err(&key, "entries on or above the diagonal must be zero: the formula must be explicit"));
            }
            a[i][j] = x;
        }
    }
    let alpha: Vec<BigRational> = k.numbers("alpha")?.into_iter().map(|x| x.0).collect();
    let b: Vec<BigRational> = k.numbers("b")?.into_iter().map(|x| x.0).collect();
    for (key, v) in [("alpha", &alpha), ("b", &b)] {
        if v.len() != m {
            return Err(k.err(key, format!("expected {m} entries (one per f-stage), found {}", v.len())));
        }
    }
    let beta2 = k.number("beta2", table.get("beta2").ok_or_else(|| k.err("beta2", "missing (it is required)"))?)?.0;
    let tolerance = match k.opt_str("tolerance")? {
        Some(t) => Some(parse_checked(&t).map_err(|why| k.err("tolerance", why))?),
        None => None,
    };
    let tol = tolerance.clone().unwrap_or_else(BigRational::zero);
    let c: Vec<BigRational> = c.into_iter().map(|x| x.0).collect();
    for i in 0..m {
        let sum: BigRational = a[i].iter().sum();
        if abs(&(&sum - &c[i])) > tol {
            return Err(k.err(&format!("A[{i}]"), "the row sum differs from c"));
        }
    }
    let claimed_order = k.int("claimed_order")?;
    if claimed_order > MAX_CHECKED_ORDER {
        return Err(k.err(
            "claimed_order",
            format!("order {claimed_order} is beyond the highest order rkarm checks ({MAX_CHECKED_ORDER})"),
        ));
    }
    let set = TreeSet::up_to(claimed_order + 1);
    let scaled = ScaledTableau::with_alpha(&a, &alpha);
    let order = Checker::new(&scaled, &set).order_limiting(&b, &beta2, &tol);
    let name = k.str("name")?;
    let f = |v: &[BigRational]| v.iter().map(to_f64).collect::<Vec<f64>>();
    let scheme = LimitingScheme {
        name: name.clone(),
        c: f(&c),
        a: a.iter().enumerate().map(|(i, r)| f(&r[..i])).collect(),
        alpha: f(&alpha),
        b: f(&b),
        beta2: to_f64(&beta2),
        order: order.max(1),
    };
    let _ = BigRational::one();
    Ok(LimitingSpec {
        origin: origin.to_string(),
        aliases: k.aliases()?,
        title: k.opt_str("title")?.unwrap_or_default(),
        source: k.str("source")?,
        claimed_order,
        order,
        tolerance,
        c,
        a,
        alpha,
        b,
        beta2,
        scheme,
        name,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Taylor's method of order 2 written as a limiting formula: x+ = x + h f + h^2/2 y''.
    const TAYLOR2: &str = r#"
name = "Taylor2"
family = "limiting"
claimed_order = 2
source = "test"
c = ["0"]
A = [[]]
alpha = ["0"]
b = ["1"]
beta2 = "1/2"
"#;

    #[test]
    fn taylor_series_method_has_order_two() {
        let t: Table = TAYLOR2.parse().unwrap();
        let m = parse_limiting(&t, "t.toml").unwrap();
        assert_eq!(m.order, 2);
        let bad: Table = TAYLOR2.replace("1/2", "1/3").parse().unwrap();
        assert_eq!(parse_limiting(&bad, "t.toml").unwrap().order, 1);
    }

    /// A 2-f-stage formula of order 3: x+ = x + h (1/3 f1 + 2/3 f(x + 3/4 h f1... )) checked by the
    /// conditions b1 + b2 = 1, b2 c2 + beta2 = 1/2, b2 c2^2 = 1/3, b2 (a21 c1 + alpha2) = 1/6 (tree [[τ]]).
    #[test]
    fn second_derivative_column_counts_for_the_tree_tau_tau() {
        // c2 = 1: b2 = 1/3, beta2 = 1/6, b1 = 2/3; [[τ]]: b2 alpha2 = 1/6 - 0 -> alpha2 = 1/2
        let text = r#"
name = "LF-test"
family = "limiting"
claimed_order = 3
source = "test"
c = ["0", "1"]
A = [[], ["1"]]
alpha = ["0", "1/2"]
b = ["2/3", "1/3"]
beta2 = "1/6"
"#;
        let t: Table = text.parse().unwrap();
        assert_eq!(parse_limiting(&t, "t.toml").unwrap().order, 3);
        let t: Table = text.replace("\"0\", \"1/2\"]", "\"0\", \"0\"]").parse().unwrap();
        assert_eq!(parse_limiting(&t, "t.toml").unwrap().order, 2);
    }
}
