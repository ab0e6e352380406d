//! Coefficients as exact numbers: the strings of a method file ("3", "-35/144",
//! "0.25", "1.5e-3") become `BigRational` without passing through a float, and
//! become the nearest `f64` for stepping.
//!
//! Limits (documented in docs/reliability.md, "Method files and coefficients"): a
//! number has at most [`MAX_DIGITS`] digits (each side of a ratio counted
//! apart) and an exponent of at most [`MAX_EXPONENT`] in size. They are far
//! beyond any real tableau (Verner's have 40-digit decimals and ratios of
//! 170-digit integers) and keep one string from costing seconds of big-integer
//! arithmetic: `"1e999999999"` would otherwise be the integer 10^999999999.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// The most digits a coefficient may have (each of p and q in "p/q").
pub const MAX_DIGITS: usize = 1000;
/// The largest |exponent| of a decimal ("1e400" is allowed, "1e1001" is not).
pub const MAX_EXPONENT: i64 = 1000;

/// Parse an exact coefficient. A decimal is the rational it writes.
pub fn parse_exact(text: &str) -> Option<BigRational> {
    parse_checked(text).ok()
}

/// Parse an exact coefficient, or say what is wrong with the string.
pub fn parse_checked(text: &str) -> Result<BigRational, String> {
    let t = text.trim();
    if t.is_empty() {
        return Err("the coefficient is empty".to_string());
    }
    if let Some((p, q)) = t.split_once('/') {
        let p = integer_part(p.trim(), "numerator")?;
        let q = integer_part(q.trim(), "denominator")?;
        if q.is_zero() {
            return Err("the denominator is zero".to_string());
        }
        return Ok(BigRational::new(p, q));
    }
    parse_decimal(t)
}

fn integer_part(t: &str, which: &str) -> Result<BigInt, String> {
    let x = parse_decimal(t).map_err(|e| format!("the {which}: {e}"))?;
    if x.denom().is_one() {
        Ok(x.numer().clone())
    } else {
        Err(format!("the {which} '{t}' is not an integer (write \"p/q\" with integers p and q)"))
    }
}

/// Whether a coefficient string is written as a terminating decimal with a
/// fractional part or exponent (as opposed to an integer or a ratio).
pub fn is_decimal(text: &str) -> bool {
    let t = text.trim();
    !t.contains('/') && (t.contains('.') || t.contains('e') || t.contains('E')) && parse_exact(t).is_some()
}

const FORMS: &str = "write an integer (\"3\"), a ratio (\"-35/144\") or a decimal (\"0.25\", \"1.5e-3\")";

fn parse_decimal(t: &str) -> Result<BigRational, String> {
    let not_a_number = || format!("'{t}' is not a number; {FORMS}");
    let (mantissa, exponent) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], parse_exponent(&t[i + 1..]).ok_or_else(not_a_number)?),
        None => (t, 0),
    };
    if exponent.abs() > MAX_EXPONENT {
        return Err(format!(
            "the exponent of '{}' is beyond rkarm's limit of {MAX_EXPONENT}; no f64 coefficient needs it",
            short(t)
        ));
    }
    let (neg, digits) = match mantissa.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, mantissa.strip_prefix('+').unwrap_or(mantissa)),
    };
    let (int_part, frac_part) = digits.split_once('.').unwrap_or((digits, ""));
    if int_part.is_empty() && frac_part.is_empty() {
        return Err(not_a_number());
    }
    if !int_part.bytes().chain(frac_part.bytes()).all(|c| c.is_ascii_digit()) {
        return Err(not_a_number());
    }
    if int_part.len() + frac_part.len() > MAX_DIGITS {
        return Err(format!(
            "'{}' has {} digits, beyond rkarm's limit of {MAX_DIGITS} per number",
            short(t),
            int_part.len() + frac_part.len()
        ));
    }
    let all: String = format!("{int_part}{frac_part}");
    let mut value = BigRational::from_integer(all.parse::<BigInt>().map_err(|_| not_a_number())?);
    let scale = exponent - frac_part.len() as i64;
    let ten = BigRational::from_integer(BigInt::from(10));
    if scale >= 0 {
        value *= num_traits::pow(ten, scale as usize);
    } else {
        value /= num_traits::pow(ten, (-scale) as usize);
    }
    Ok(if neg { -value } else { value })
}

/// An exponent: optional sign and ASCII digits (no '_', no spaces inside).
fn parse_exponent(t: &str) -> Option<i64> {
    let digits = t.strip_prefix(['+', '-']).unwrap_or(t);
    if digits.is_empty() || !digits.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    // saturate: any exponent beyond the limit is reported as such, however long
    let magnitude = digits.trim_start_matches('0');
    let value: i64 = if magnitude.len() > 18 { i64::MAX } else { magnitude.parse().unwrap_or(0) };
    Some(if t.starts_with('-') { -value } else { value })
}

/// The start of a long string, for messages.
/// At most 40 characters of `t` for a message (a long coefficient ends in "...").
pub(crate) fn short(t: &str) -> String {
    if t.chars().count() <= 40 {
        t.to_string()
    } else {
        format!("{}...", t.chars().take(40).collect::<String>())
    }
}

/// Why an exact coefficient cannot be stepped with in f64: it overflows to
/// +-inf, or it is not zero but rounds to 0.0. `None` when it is fine.
pub fn f64_problem(x: &BigRational) -> Option<String> {
    let v = to_f64(x);
    if !v.is_finite() {
        Some("is too large for a 64-bit float (it would be stepped with as infinity); scale the method or check the exponent".to_string())
    } else if v == 0.0 && !x.is_zero() {
        Some(
            "is not zero but too small for a 64-bit float (it would be stepped with as 0); write 0 if that is meant"
                .to_string(),
        )
    } else {
        None
    }
}

/// The f64 nearest to an exact rational (correctly rounded for the usual
/// sizes; huge numerators fall back to num-rational's conversion).
pub fn to_f64(x: &BigRational) -> f64 {
    let (p, q) = (x.numer(), x.denom());
    let limit = BigInt::from(1u64 << 53);
    if p.abs() <= limit && q <= &limit {
        // both exact in f64: IEEE division rounds correctly
        return p.to_f64().unwrap() / q.to_f64().unwrap();
    }
    x.to_f64().unwrap_or(f64::NAN)
}

/// Render a rational as "p/q" (or "p" when q = 1).
pub fn to_string(x: &BigRational) -> String {
    if x.denom().is_one() {
        x.numer().to_string()
    } else {
        format!("{}/{}", x.numer(), x.denom())
    }
}

pub fn abs(x: &BigRational) -> BigRational {
    if x.is_negative() {
        -x.clone()
    } else {
        x.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(p: i64, q: i64) -> BigRational {
        BigRational::new(BigInt::from(p), BigInt::from(q))
    }

    #[test]
    fn parses_the_forms_of_a_method_file() {
        assert_eq!(parse_exact("-35/144"), Some(r(-35, 144)));
        assert_eq!(parse_exact("3"), Some(r(3, 1)));
        assert_eq!(parse_exact("0.25"), Some(r(1, 4)));
        assert_eq!(parse_exact("-1.5e-3"), Some(r(-3, 2000)));
        assert_eq!(parse_exact("2.5E2"), Some(r(250, 1)));
        assert_eq!(parse_exact(".5"), Some(r(1, 2)));
        for bad in ["", "1/0", "abc", "1/2/3", "0.5/2", "--1", "1e"] {
            assert_eq!(parse_exact(bad), None, "{bad}");
        }
    }

    #[test]
    fn converts_to_the_nearest_double() {
        assert_eq!(to_f64(&r(1, 3)), 1.0 / 3.0);
        assert_eq!(to_f64(&parse_exact("0.1").unwrap()), 0.1);
        let big = parse_exact("0.0526001519587677318785587544488").unwrap();
        assert_eq!(to_f64(&big), 0.052_600_151_958_767_73);
    }
}
