//! Every number of a scene file, checked where it is written: finite, and either zero or of
//! a magnitude every number type carries through the renderer's products and squares.
//! Checked on the parsed document before it is read into the description, so the error
//! points at the number itself, whichever key it belongs to.

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::{Error, Location};

/// The largest magnitude a scene number may have.
pub const MAX_MAGNITUDE: f64 = 1e30;

/// The smallest non-zero magnitude a scene number may have.
pub const MIN_MAGNITUDE: f64 = 1e-30;

/// One step of a key's path: a table's key or an array's index. Borrowed from the document,
/// so that walking it allocates nothing per number (a scene of 66 000 spheres has 400 000).
#[derive(Clone, Copy)]
enum Step<'d> {
    Key(&'d str),
    Index(usize),
}

/// Checks every float in `root` (integers are whole numbers within `i64`, always in range);
/// the first out of range is reported with its place and its key (`objects[2].radius`).
pub fn check<'d>(root: &'d DeTable<'_>, path: &std::path::Path, text: &str) -> Result<(), Error> {
    // The steps walked so far as (parent entry, step): a key's full name is built only for
    // an error, so that deep nesting costs memory linear in the document.
    let mut keys: Vec<(usize, Step<'d>)> = vec![(0, Step::Key(""))];
    let mut stack: Vec<(&'d Spanned<DeValue<'_>>, usize)> = Vec::new();
    push_table(root, 0, &mut keys, &mut stack);
    while let Some((value, key)) = stack.pop() {
        let number = match value.get_ref() {
            DeValue::Float(f) => parse_float(f.as_str()),
            DeValue::Array(a) => {
                for (n, v) in a.iter().enumerate().rev() {
                    keys.push((key, Step::Index(n)));
                    stack.push((v, keys.len() - 1));
                }
                continue;
            }
            DeValue::Table(t) => {
                push_table(t, key, &mut keys, &mut stack);
                continue;
            }
            _ => continue,
        };
        let ok = number.is_some_and(|x| {
            x.is_finite() && (x == 0.0 || (MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&x.abs()))
        });
        if !ok {
            return Err(Error::Invalid {
                location: Location::from_offset(path, text, value.span().start),
                field: name(&keys, key),
                expected: format!(
                    "a finite number that is 0 or of magnitude {MIN_MAGNITUDE:e} to {MAX_MAGNITUDE:e}"
                ),
            });
        }
    }
    Ok(())
}

/// A TOML float's value; only a literal with digit separators (`1_000.5`) is copied.
fn parse_float(literal: &str) -> Option<f64> {
    if literal.contains('_') {
        literal.replace('_', "").parse().ok()
    } else {
        literal.parse().ok()
    }
}

/// Pushes a table's entries so that they pop in order.
fn push_table<'d, 'i>(
    t: &'d DeTable<'i>,
    parent: usize,
    keys: &mut Vec<(usize, Step<'d>)>,
    stack: &mut Vec<(&'d Spanned<DeValue<'i>>, usize)>,
) {
    let first = stack.len();
    for (k, v) in t.iter() {
        keys.push((parent, Step::Key(k.get_ref())));
        stack.push((v, keys.len() - 1));
    }
    stack[first..].reverse();
}

/// The dotted name of key entry `i`.
fn name(keys: &[(usize, Step<'_>)], mut i: usize) -> String {
    let mut parts = Vec::new();
    while i != 0 {
        parts.push(keys[i].1);
        i = keys[i].0;
    }
    let mut out = String::new();
    for p in parts.iter().rev() {
        match p {
            Step::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Step::Index(n) => {
                out.push('[');
                out.push_str(&n.to_string());
                out.push(']');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checked(text: &str) -> Result<(), Error> {
        let document = DeTable::parse(text).expect("toml");
        check(document.get_ref(), std::path::Path::new("s.toml"), text)
    }

    #[test]
    fn a_bad_number_is_named_by_its_full_key() {
        let text = "[camera]\nfov = 40.0\n[[objects]]\nradius = 1.0\n\
                    [[objects]]\nposition = [0.0, [1.5, 1e-40], 2.0]\n";
        match checked(text) {
            Err(Error::Invalid {
                location, field, ..
            }) => {
                assert_eq!(field, "objects[1].position[1][1]");
                assert_eq!(location.line, 6, "{location:?}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn separated_digits_and_plain_numbers_pass() {
        checked("a = 1_000.5\nb = [0.0, -2.5e3]\n[c]\nd = 1e30\n").expect("in range");
        assert!(checked("a = 1_000_000.0e30\n").is_err());
    }
}
