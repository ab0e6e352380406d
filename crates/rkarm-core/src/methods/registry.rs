//! The built-in methods: every `methods/*.toml` file, embedded at build time.

use crate::error::{CoreError, Result};
use crate::methods::spec::{parse_table, ExactTableau, TableauText};
use crate::methods::special::files::{checked_family, parse_limiting, parse_mean, LimitingSpec, MeanSpec};
use std::sync::OnceLock;

include!(concat!(env!("OUT_DIR"), "/builtin_methods.rs"));

/// Every built-in method, by family.
#[derive(Debug, Default)]
pub struct Registry {
    pub tableaux: Vec<ExactTableau>,
    pub means: Vec<MeanSpec>,
    pub limiting: Vec<LimitingSpec>,
}

/// A built-in method of any family.
#[derive(Debug, Clone, Copy)]
pub enum BuiltinMethod<'a> {
    Tableau(&'a ExactTableau),
    Mean(&'a MeanSpec),
    Limiting(&'a LimitingSpec),
}

impl BuiltinMethod<'_> {
    pub fn name(&self) -> &str {
        match self {
            BuiltinMethod::Tableau(m) => &m.name,
            BuiltinMethod::Mean(m) => &m.name,
            BuiltinMethod::Limiting(m) => &m.name,
        }
    }
    pub fn aliases(&self) -> &[String] {
        match self {
            BuiltinMethod::Tableau(m) => &m.aliases,
            BuiltinMethod::Mean(m) => &m.aliases,
            BuiltinMethod::Limiting(m) => &m.aliases,
        }
    }
}

static REGISTRY: OnceLock<std::result::Result<Registry, CoreError>> = OnceLock::new();

/// Parse one method file of any family.
fn load_into(reg: &mut Registry, file: &str, text: &str) -> Result<()> {
    let origin = format!("methods/{file}");
    let table = parse_table(text, &origin)?;
    match checked_family(&table, &origin)? {
        "nonlinear-mean" => reg.means.push(parse_mean(&table, &origin)?),
        "limiting" => reg.limiting.push(parse_limiting(&table, &origin)?),
        _ => reg.tableaux.push(TableauText::from_table(&table, &origin)?.build(true)?),
    }
    Ok(())
}

/// All built-in methods of every family, parsed and checked once.
pub fn registry() -> Result<&'static Registry> {
    let loaded = REGISTRY.get_or_init(|| {
        let mut reg = Registry::default();
        for (file, text) in BUILTIN_METHOD_FILES {
            load_into(&mut reg, file, text)?;
        }
        Ok(reg)
    });
    loaded.as_ref().map_err(Clone::clone)
}

/// All built-in Butcher tableaux.
pub fn builtin() -> Result<&'static [ExactTableau]> {
    Ok(&registry()?.tableaux)
}

/// Every built-in method of any family, in file order within each family.
pub fn all() -> Result<Vec<BuiltinMethod<'static>>> {
    let reg = registry()?;
    Ok(reg
        .tableaux
        .iter()
        .map(BuiltinMethod::Tableau)
        .chain(reg.means.iter().map(BuiltinMethod::Mean))
        .chain(reg.limiting.iter().map(BuiltinMethod::Limiting))
        .collect())
}

fn normalise(name: &str) -> String {
    name.trim().to_lowercase().replace(['_', ' '], "-")
}

/// Look a method up by its name or any alias (case-insensitive; '_', ' ' and
/// '-' are the same). An unknown name gives the closest matches.
pub fn find(name: &str) -> Result<&'static ExactTableau> {
    match find_any(name)? {
        BuiltinMethod::Tableau(m) => Ok(m),
        other => Err(CoreError::invalid(
            "method",
            format!("{} is not a Butcher tableau (it is a special method); use it through the drivers", other.name()),
        )),
    }
}

/// A built-in method of any family by name or alias.
pub fn find_any(name: &str) -> Result<BuiltinMethod<'static>> {
    let all = all()?;
    let key = normalise(name);
    if let Some(m) = all.iter().find(|m| normalise(m.name()) == key || m.aliases().iter().any(|a| normalise(a) == key))
    {
        return Ok(*m);
    }
    let mut scored: Vec<(usize, &str)> = all
        .iter()
        .flat_map(|m| {
            std::iter::once(m.name()).chain(m.aliases().iter().map(String::as_str)).map(move |n| (n, m.name()))
        })
        .map(|(n, canonical)| (edit_distance(&key, &normalise(n)), canonical))
        .collect();
    scored.sort();
    let mut suggestions: Vec<String> = Vec::new();
    let limit = (key.chars().count() / 2).max(2);
    for (d, canonical) in scored {
        if d <= limit && !suggestions.iter().any(|s| s == canonical) {
            suggestions.push(canonical.to_string());
        }
        if suggestions.len() == 3 {
            break;
        }
    }
    Err(CoreError::UnknownMethod { name: name.to_string(), suggestions })
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_method_has_its_claimed_order() {
        for m in builtin().unwrap() {
            assert_eq!(m.order, m.claimed_order, "{}", m.name);
            for e in &m.embedded {
                assert_eq!(e.order, e.claimed_order, "{} embedded", m.name);
            }
        }
    }

    #[test]
    fn names_and_aliases_resolve() {
        assert_eq!(find("rkam").unwrap().name, "RK4");
        assert_eq!(find("RK_Butcher").unwrap().name, "RK-Butcher");
        match find("rk-buthcer") {
            Err(CoreError::UnknownMethod { suggestions, .. }) => assert_eq!(suggestions[0], "RK-Butcher"),
            other => panic!("{other:?}"),
        }
    }
}

#[cfg(test)]
mod dense_tests {
    use super::*;

    #[test]
    fn every_dense_output_has_its_claimed_order() {
        let mut with_dense = 0;
        for m in builtin().unwrap() {
            if let Some(d) = &m.dense {
                assert_eq!(m.dense_order(), Some(d.claimed_order), "{} dense output", m.name);
                with_dense += 1;
            }
        }
        assert!(with_dense >= 7);
    }
}
