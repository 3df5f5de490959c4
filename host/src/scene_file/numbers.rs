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

/// Checks every float in `root` (integers are whole numbers within `i64`, always in range);
/// the first out of range is reported with its place and its key (`objects[2].radius`).
pub fn check<'d>(root: &'d DeTable<'_>, path: &std::path::Path, text: &str) -> Result<(), Error> {
    // The keys walked so far as (parent entry, name): a key's full name is built only for
    // an error, so that deep nesting costs memory linear in the document.
    let mut keys: Vec<(usize, String)> = vec![(0, String::new())];
    let mut stack: Vec<(&'d Spanned<DeValue<'_>>, usize)> = Vec::new();
    push_table(root, 0, &mut keys, &mut stack);
    while let Some((value, key)) = stack.pop() {
        let number = match value.get_ref() {
            DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
            DeValue::Array(a) => {
                for (n, v) in a.iter().enumerate().rev() {
                    keys.push((key, format!("[{n}]")));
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

/// Pushes a table's entries so that they pop in order.
fn push_table<'d, 'i>(
    t: &'d DeTable<'i>,
    parent: usize,
    keys: &mut Vec<(usize, String)>,
    stack: &mut Vec<(&'d Spanned<DeValue<'i>>, usize)>,
) {
    let first = stack.len();
    for (k, v) in t.iter() {
        keys.push((parent, k.get_ref().to_string()));
        stack.push((v, keys.len() - 1));
    }
    stack[first..].reverse();
}

/// The dotted name of key entry `i`.
fn name(keys: &[(usize, String)], mut i: usize) -> String {
    let mut parts = Vec::new();
    while i != 0 {
        parts.push(keys[i].1.as_str());
        i = keys[i].0;
    }
    let mut out = String::new();
    for p in parts.iter().rev() {
        if !out.is_empty() && !p.starts_with('[') {
            out.push('.');
        }
        out.push_str(p);
    }
    out
}
