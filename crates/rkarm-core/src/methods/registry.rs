//! The built-in methods: every `methods/*.toml` file, embedded at build time.

use crate::error::{CoreError, Result};
use crate::methods::spec::{parse_table, ExactTableau, TableauText};
use crate::methods::special::files::{checked_family, parse_limiting, parse_mean, LimitingSpec, MeanSpec};
use std::sync::OnceLock;

include!(concat!(env!("OUT_DIR"), "/builtin_methods.rs"));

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
    /// Tableaux first, then the nonlinear means, then the limiting formulas (the order of `all`).
    fn family_rank(&self) -> u8 {
        match self {
            BuiltinMethod::Tableau(_) => 0,
            BuiltinMethod::Mean(_) => 1,
            BuiltinMethod::Limiting(_) => 2,
        }
    }
}

/// A method file's method, parsed and checked.
#[derive(Debug)]
enum Built {
    Tableau(ExactTableau),
    Mean(MeanSpec),
    Limiting(LimitingSpec),
}

/// One built-in method file: its names are read with every file's, its method is built (checked, its
/// order computed from the rooted trees, exactly) the first time it is asked for. Building them all
/// takes most of a second, and a run needs one or two.
#[derive(Debug)]
struct Entry {
    file: &'static str,
    text: &'static str,
    name: String,
    aliases: Vec<String>,
    method: OnceLock<Result<Built>>,
}

impl Entry {
    fn read(file: &'static str, text: &'static str) -> Result<Entry> {
        let origin = format!("methods/{file}");
        let table = parse_table(text, &origin)?;
        let name = table.get("name").and_then(|v| v.as_str()).map(str::to_string);
        let name = name.ok_or_else(|| CoreError::file(&origin, "name", "expected a string".to_string()))?;
        let aliases = match table.get("aliases").and_then(|v| v.as_array()) {
            Some(list) => list.iter().filter_map(|v| v.as_str().map(str::to_string)).collect(),
            None => Vec::new(),
        };
        Ok(Entry { file, text, name, aliases, method: OnceLock::new() })
    }

    fn method(&'static self) -> Result<BuiltinMethod<'static>> {
        match self.method.get_or_init(|| build(self.file, self.text)) {
            Ok(Built::Tableau(m)) => Ok(BuiltinMethod::Tableau(m)),
            Ok(Built::Mean(m)) => Ok(BuiltinMethod::Mean(m)),
            Ok(Built::Limiting(m)) => Ok(BuiltinMethod::Limiting(m)),
            Err(e) => Err(e.clone()),
        }
    }

    fn is_called(&self, key: &str) -> bool {
        normalise(&self.name) == key || self.aliases.iter().any(|a| normalise(a) == key)
    }
}

/// Parse and check one method file of any family.
fn build(file: &str, text: &str) -> Result<Built> {
    let origin = format!("methods/{file}");
    let table = parse_table(text, &origin)?;
    Ok(match checked_family(&table, &origin)? {
        "nonlinear-mean" => Built::Mean(parse_mean(&table, &origin)?),
        "limiting" => Built::Limiting(parse_limiting(&table, &origin)?),
        _ => Built::Tableau(TableauText::from_table(&table, &origin)?.build(true)?),
    })
}

static ENTRIES: OnceLock<std::result::Result<Vec<Entry>, CoreError>> = OnceLock::new();

/// Every built-in method file, its names read.
fn entries() -> Result<&'static [Entry]> {
    let read =
        ENTRIES.get_or_init(|| BUILTIN_METHOD_FILES.iter().map(|(file, text)| Entry::read(file, text)).collect());
    read.as_deref().map_err(Clone::clone)
}

/// All built-in Butcher tableaux, in file order.
pub fn builtin() -> Result<Vec<&'static ExactTableau>> {
    Ok(all()?.into_iter().filter_map(|m| if let BuiltinMethod::Tableau(t) = m { Some(t) } else { None }).collect())
}

/// Every built-in method of any family (each built now if it was not yet), in file order within each family.
pub fn all() -> Result<Vec<BuiltinMethod<'static>>> {
    let mut methods = entries()?.iter().map(Entry::method).collect::<Result<Vec<_>>>()?;
    methods.sort_by_key(BuiltinMethod::family_rank); // stable: file order within a family
    Ok(methods)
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

/// A built-in method of any family by name or alias (only that one is built).
pub fn find_any(name: &str) -> Result<BuiltinMethod<'static>> {
    let entries = entries()?;
    let key = normalise(name);
    if let Some(entry) = entries.iter().find(|e| e.is_called(&key)) {
        return entry.method();
    }
    let mut scored: Vec<(usize, &str)> = entries
        .iter()
        .flat_map(|e| std::iter::once(&e.name).chain(&e.aliases).map(move |n| (n.as_str(), e.name.as_str())))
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

    /// The names read from every file before its method is built are the built method's own.
    #[test]
    fn the_names_read_first_are_the_built_methods() {
        for entry in entries().unwrap() {
            let m = entry.method().unwrap();
            assert_eq!((m.name(), m.aliases()), (entry.name.as_str(), entry.aliases.as_slice()), "{}", entry.file);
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
