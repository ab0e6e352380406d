//! Property-based tests (proptest) of the coefficient parser, the method-file
//! reader and the stepper. The case counts are kept small so that
//! `cargo test -p rkarm-core` stays a matter of seconds; raise them with
//! `PROPTEST_CASES=10000 cargo test -p rkarm-core --test properties`.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, ToPrimitive, Zero};
use proptest::prelude::*;
use rkarm_core::integrate::steppers::{Stepper, TableauStepper};
use rkarm_core::integrate::system::{LinearSystem, OdeSystem};
use rkarm_core::methods::number::{parse_checked, parse_exact, to_f64, MAX_DIGITS, MAX_EXPONENT};
use rkarm_core::methods::registry::builtin;
use rkarm_core::methods::spec::TableauText;
use rkarm_core::methods::tableau::Tableau;
use rkarm_core::{CoreError, Result};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

fn ten_pow(k: i64) -> BigRational {
    let p = num_traits::pow(BigInt::from(10), k.unsigned_abs() as usize);
    if k >= 0 {
        BigRational::from_integer(p)
    } else {
        BigRational::new(BigInt::one(), p)
    }
}

/// Strings made of the characters a coefficient is written with, plus some others.
fn number_like() -> impl Strategy<Value = String> {
    prop::collection::vec(
        prop_oneof![
            8 => prop::char::ranges(vec!['0'..='9'].into()),
            1 => Just('.'), 1 => Just('e'), 1 => Just('E'), 1 => Just('-'), 1 => Just('+'), 1 => Just('/'),
            1 => Just(' '), 1 => Just('_'), 1 => Just('١'), 1 => Just('９'), 1 => any::<char>(),
        ],
        0..40,
    )
    .prop_map(|cs| cs.into_iter().collect())
}

proptest! {
    #![proptest_config(config(512))]

    /// No string makes the parser panic, and an error always says something.
    #[test]
    fn the_parser_never_panics(s in prop_oneof![any::<String>(), number_like()]) {
        if let Err(why) = parse_checked(&s) {
            prop_assert!(!why.is_empty());
        }
    }

    /// "p/q" is the rational p/q, exactly.
    #[test]
    fn ratios_round_trip(p in any::<i64>(), q in any::<i64>().prop_filter("q != 0", |q| *q != 0)) {
        let x = parse_exact(&format!("{p}/{q}")).unwrap();
        prop_assert_eq!(x, BigRational::new(BigInt::from(p), BigInt::from(q)));
    }

    /// A decimal "I.Fe±E" is the rational (IF) 10^(E - len F), exactly.
    #[test]
    fn decimals_round_trip(
        neg in any::<bool>(), int in "[0-9]{0,25}", frac in "[0-9]{0,25}", exp in -60i64..60,
        marker in prop_oneof![Just("e"), Just("E")], plus in any::<bool>(),
    ) {
        prop_assume!(!(int.is_empty() && frac.is_empty()));
        let sign = if neg { "-" } else { "" };
        let exp_text = if exp >= 0 && plus { format!("+{exp}") } else { exp.to_string() };
        let text = format!("{sign}{int}.{frac}{marker}{exp_text}");
        let digits: BigInt = format!("0{int}{frac}").parse().unwrap();
        let mut expected = BigRational::from_integer(digits) * ten_pow(exp - frac.len() as i64);
        if neg {
            expected = -expected;
        }
        prop_assert_eq!(parse_exact(&text).unwrap(), expected);
    }

    /// Exponents beyond the limit and numbers with too many digits are refused, naming the limit.
    #[test]
    fn the_limits_are_errors_that_name_them(extra in 1i64..1_000_000_000, more in 1usize..50) {
        let why = parse_checked(&format!("1e{}", MAX_EXPONENT + extra)).unwrap_err();
        prop_assert!(why.contains(&MAX_EXPONENT.to_string()), "{}", why);
        let why = parse_checked(&"7".repeat(MAX_DIGITS + more)).unwrap_err();
        prop_assert!(why.contains(&MAX_DIGITS.to_string()), "{}", why);
    }

    /// The f64 of a decimal is the nearest double (Rust's own parser rounds correctly).
    #[test]
    fn decimals_become_the_nearest_double(mantissa in 1u64..u64::MAX, exp in -320i64..300, neg in any::<bool>()) {
        let text = format!("{}{mantissa}e{exp}", if neg { "-" } else { "" });
        let x = parse_exact(&text).unwrap();
        prop_assert_eq!(to_f64(&x), text.parse::<f64>().unwrap());
    }

    /// The f64 of any ratio is the nearest double: no neighbour is closer.
    #[test]
    fn ratios_become_the_nearest_double(p in "-?[1-9][0-9]{0,40}", q in "[1-9][0-9]{0,40}") {
        let x = parse_exact(&format!("{p}/{q}")).unwrap();
        let v = to_f64(&x);
        prop_assert!(v.is_finite() && v != 0.0);
        let distance = |d: f64| (BigRational::from_float(d).unwrap() - &x).abs();
        let (down, up) = (next_down(v), next_up(v));
        prop_assert!(distance(v) <= distance(up) && distance(v) <= distance(down), "{p}/{q} -> {v}");
    }
}

fn next_up(v: f64) -> f64 {
    if v >= 0.0 {
        f64::from_bits(v.to_bits() + 1)
    } else {
        f64::from_bits(v.to_bits() - 1)
    }
}

fn next_down(v: f64) -> f64 {
    -next_up(-v)
}

trait Abs {
    fn abs(self) -> Self;
}

impl Abs for BigRational {
    fn abs(self) -> Self {
        if self < BigRational::zero() {
            -self
        } else {
            self
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The method-file reader

/// TOML-ish text: the characters and words of a method file in random order.
fn tomlish() -> impl Strategy<Value = String> {
    prop::collection::vec(
        prop_oneof![
            Just("name"),
            Just("stages"),
            Just("claimed_order"),
            Just("source"),
            Just("A"),
            Just("b"),
            Just("c"),
            Just("tolerance"),
            Just("embedded"),
            Just("dense"),
            Just("family"),
            Just(" = "),
            Just("\n"),
            Just("["),
            Just("]"),
            Just("[["),
            Just("]]"),
            Just("{"),
            Just("}"),
            Just(", "),
            Just("\""),
            Just("'"),
            Just("#"),
            Just("1/2"),
            Just("0.5"),
            Just("1e400"),
            Just("-3"),
            Just("nan"),
            Just("inf"),
            Just("true"),
            Just("."),
            Just("\"\"\""),
            Just("\\"),
            Just("\u{0}"),
            Just("é"),
        ],
        0..80,
    )
    .prop_map(|parts| parts.concat())
}

/// A coefficient string, mostly valid, sometimes strange.
fn coefficient() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (-9i32..10, 1i32..13).prop_map(|(p, q)| format!("\"{p}/{q}\"")),
        1 => (-2.0f64..2.0).prop_map(|x| format!("\"{x}\"")),
        1 => prop::sample::select(vec![
            "\"nan\"", "\"inf\"", "\"1e400\"", "\"1e-400\"", "\"1e999999999\"", "\"1/0\"", "\"\"", "\"1//2\"", "\"x\"",
            "1", "-1", "1.5", "true", "[]", "\"９\"", "\" 1/2 \"",
        ])
        .prop_map(str::to_string),
    ]
}

/// A table shaped like a method file (the right keys, arrays of plausible lengths).
fn method_shaped() -> impl Strategy<Value = String> {
    (1usize..6).prop_flat_map(|s| {
        let row = |i: usize| prop::collection::vec(coefficient(), i..=i).prop_map(|v| format!("[{}]", v.join(", ")));
        let rows: Vec<_> = (0..s).map(row).collect();
        (
            Just(s),
            prop::collection::vec(coefficient(), s..=s),
            prop::collection::vec(coefficient(), s..=s),
            rows,
            prop_oneof![Just(s), 0usize..8],
            prop_oneof![1usize..6, 0usize..20],
            prop::option::of(coefficient()),
        )
            .prop_map(|(s, b, c, a, stages, order, tol)| {
                let tol = tol.map(|t| format!("tolerance = {t}\n")).unwrap_or_default();
                let _ = s;
                format!(
                    "name = \"m\"\nsource = \"p\"\nstages = {stages}\nclaimed_order = {order}\n{tol}b = [{}]\nc = [{}]\nA = [{}]\n",
                    b.join(", "),
                    c.join(", "),
                    a.join(", ")
                )
            })
    })
}

fn load(text: &str) -> Result<()> {
    TableauText::from_toml_str(text, "case.toml")?.build(false).map(|_| ())
}

fn names_the_file_and_a_key(e: &CoreError) -> bool {
    matches!(e, CoreError::MethodFile { file, key, message } if file == "case.toml" && !key.is_empty() && !message.is_empty())
}

proptest! {
    #![proptest_config(config(256))]

    /// Any text: a method or an error naming the file and a key; never a panic.
    #[test]
    fn the_reader_never_panics_on_tomlish_text(text in tomlish()) {
        if let Err(e) = load(&text) {
            prop_assert!(names_the_file_and_a_key(&e), "{e:?}");
        }
    }

    /// Any method-shaped table: a method or an error naming a key; never a panic.
    #[test]
    fn the_reader_never_panics_on_method_shaped_tables(text in method_shaped()) {
        if let Err(e) = load(&text) {
            prop_assert!(names_the_file_and_a_key(&e), "{e:?}\n{text}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The stepper

/// One step of every built-in tableau.
fn one_step<S: OdeSystem>(tab: &Tableau, sys: &mut S, t: f64, h: f64, y: &[f64]) -> Vec<f64> {
    let mut stepper = TableauStepper::new(tab, y.len());
    let mut out = vec![0.0; y.len()];
    stepper.step(sys, t, h, y, &mut out).unwrap();
    out
}

/// The stability polynomial's coefficients b^T A^(k-1) e (k = 0..s), exactly, then as f64.
fn stability_coefficients(a: &[Vec<BigRational>], b: &[BigRational]) -> Vec<f64> {
    let s = b.len();
    let mut v = vec![BigRational::one(); s];
    let mut out = vec![1.0];
    for _ in 0..s {
        let dot: BigRational = b.iter().zip(&v).map(|(x, y)| x * y).sum();
        out.push(dot.to_f64().unwrap());
        v = (0..s).map(|i| (0..i).map(|j| &a[i][j] * &v[j]).sum()).collect();
    }
    out
}

/// Each built-in tableau, its stability polynomial, and that of |A|, |b| (which bounds
/// how rounding errors in the stages can grow: Verner's A has entries of size 200).
/// A tableau, its stability polynomial's coefficients and those of |A|, |b|.
type WithPolynomials = (Tableau, Vec<f64>, Vec<f64>);

fn tableaux() -> &'static [WithPolynomials] {
    static ALL: std::sync::OnceLock<Vec<WithPolynomials>> = std::sync::OnceLock::new();
    ALL.get_or_init(all_tableaux)
}

fn all_tableaux() -> Vec<WithPolynomials> {
    let abs = |x: &BigRational| if x < &BigRational::zero() { -x.clone() } else { x.clone() };
    builtin()
        .unwrap()
        .iter()
        .map(|m| {
            let a_abs: Vec<Vec<BigRational>> = m.a.iter().map(|r| r.iter().map(abs).collect()).collect();
            let b_abs: Vec<BigRational> = m.b.iter().map(abs).collect();
            (Tableau::from_spec(m), stability_coefficients(&m.a, &m.b), stability_coefficients(&a_abs, &b_abs))
        })
        .collect()
}

struct Constant(Vec<f64>);

impl OdeSystem for Constant {
    fn dim(&self) -> usize {
        self.0.len()
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], dydt: &mut [f64]) -> Result<()> {
        dydt.copy_from_slice(&self.0);
        Ok(())
    }
}

fn close(x: f64, y: f64, scale: f64) -> bool {
    (x - y).abs() <= 1e-12 * scale.max(1.0)
}

proptest! {
    #![proptest_config(config(24))]

    /// y' = lambda y: one step is R(h lambda) y, R from the exact tableau.
    #[test]
    fn a_step_on_the_test_equation_is_the_stability_polynomial(
        lambda in -3.0f64..1.0, h in 0.001f64..0.5, y0 in -5.0f64..5.0, t in -10.0f64..10.0,
    ) {
        for (tab, coeffs, abs_coeffs) in tableaux() {
            let mut sys = LinearSystem::new(vec![lambda], vec![0.0]).unwrap();
            let z = h * lambda;
            let r = coeffs.iter().rev().fold(0.0, |acc, c| acc * z + c);
            let bound = abs_coeffs.iter().rev().fold(0.0, |acc, c| acc * z.abs() + c);
            let got = one_step(tab, &mut sys, t, h, &[y0])[0];
            let tol = 16.0 * tab.stages as f64 * f64::EPSILON * bound * y0.abs();
            prop_assert!((got - r * y0).abs() <= tol, "{}: {got} vs {} (tolerance {tol:e})", tab.name, r * y0);
        }
    }

    /// A constant right-hand side f: one step is y + h f (the weights sum to 1), up to rounding.
    #[test]
    fn a_constant_right_hand_side_moves_by_h_f(
        f in prop::collection::vec(-100.0f64..100.0, 1..4), h in -1.0f64..1.0, y0 in -100.0f64..100.0,
    ) {
        for (tab, _, _) in tableaux() {
            let y = vec![y0; f.len()];
            let got = one_step(tab, &mut Constant(f.clone()), 0.0, h, &y);
            for (k, fk) in f.iter().enumerate() {
                prop_assert!(close(got[k], y0 + h * fk, y0.abs() + (h * fk).abs()), "{}: {} vs {}", tab.name, got[k], y0 + h * fk);
            }
        }
    }

    /// A linear system: the step is linear in y.
    #[test]
    fn a_step_of_a_linear_system_is_linear_in_y(
        a in prop::collection::vec(-2.0f64..2.0, 4), y1 in prop::collection::vec(-3.0f64..3.0, 2),
        y2 in prop::collection::vec(-3.0f64..3.0, 2), alpha in -2.0f64..2.0, h in 0.001f64..0.3,
    ) {
        for (tab, _, abs_coeffs) in tableaux() {
            let mut sys = LinearSystem::new(a.clone(), vec![0.0, 0.0]).unwrap();
            let mix: Vec<f64> = y1.iter().zip(&y2).map(|(p, q)| p + alpha * q).collect();
            let s1 = one_step(tab, &mut sys, 0.0, h, &y1);
            let s2 = one_step(tab, &mut sys, 0.0, h, &y2);
            let sm = one_step(tab, &mut sys, 0.0, h, &mix);
            // |A| <= 4 in the max norm: |h A| <= 4 h bounds the growth of rounding errors
            let bound = abs_coeffs.iter().rev().fold(0.0, |acc, c| acc * 4.0 * h + c);
            let tol = 64.0 * tab.stages as f64 * f64::EPSILON * bound * 10.0 * (1.0 + alpha.abs());
            for k in 0..2 {
                let expected = s1[k] + alpha * s2[k];
                prop_assert!((sm[k] - expected).abs() <= tol, "{}: {} vs {expected} (tolerance {tol:e})", tab.name, sm[k]);
            }
        }
    }
}
