//! Parameters by their dotted path in a job's or a scene's JSON
//! (`model.material.friction_coefficient`): the leaves of a tree, the known
//! paths nearest a wrong one, and the one setter of a leaf, which a spec's
//! axes and `sweep simulate --set` share, with one wording of its errors.

use std::fmt;

use serde_json::Value;

/// Why a dotted path names no single parameter of a tree.
#[derive(Clone, Debug, PartialEq)]
pub enum PathError {
    /// No parameter has this path: the nearest known paths, and the tree's
    /// top-level names.
    Unknown {
        path: String,
        nearest: Vec<String>,
        roots: Vec<String>,
    },
    /// The path names a group of parameters: its leaves.
    Group { path: String, leaves: Vec<String> },
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            PathError::Unknown {
                path,
                nearest,
                roots,
            } => write!(
                f,
                "unknown parameter path {path:?}; nearest known paths: {} (any leaf of {})",
                nearest.join(", "),
                one_of(roots)
            ),
            PathError::Group { path, leaves } => write!(
                f,
                "{path:?} is a group, not a parameter: name one of its leaves ({})",
                leaves.join(", ")
            ),
        }
    }
}

impl std::error::Error for PathError {}

/// "a, b or c".
fn one_of(names: &[String]) -> String {
    match names {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Every leaf path of a tree (`model.material.poisson_ratio`, `particles`, …),
/// in the tree's order.
pub fn leaf_paths(tree: &Value) -> Vec<String> {
    fn walk(prefix: &str, v: &Value, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, x, out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }
    let mut out = Vec::new();
    walk("", tree, &mut out);
    out
}

/// Edit distance between two strings (by characters).
fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The known paths nearest to `path`: those that contain it (a prefix such as
/// `protocol.dt`), then those whose field name starts like its own, then by
/// edit distance.
pub fn nearest_paths(path: &str, known: &[String]) -> Vec<String> {
    let last = path.rsplit('.').next().unwrap_or(path);
    let mut scored: Vec<(usize, &String)> = known
        .iter()
        .map(|k| {
            let kl = k.rsplit('.').next().unwrap_or(k);
            let d = if k.contains(path) {
                0
            } else if kl.starts_with(last) || last.starts_with(kl) {
                1
            } else {
                2 + levenshtein(path, k).min(levenshtein(last, kl) + 2)
            };
            (d, k)
        })
        .collect();
    scored.sort();
    scored.into_iter().take(3).map(|(_, k)| k.clone()).collect()
}

/// The JSON pointer of a dotted path.
fn pointer(path: &str) -> String {
    format!("/{}", path.replace('.', "/"))
}

/// Ok when `path` names one parameter (a leaf) of `tree`; else why not.
pub fn check_leaf(tree: &Value, path: &str) -> Result<(), PathError> {
    let leaves = leaf_paths(tree);
    if leaves.iter().any(|k| k == path) {
        return Ok(());
    }
    if let Some(Value::Object(_)) = tree.pointer(&pointer(path)) {
        return Err(PathError::Group {
            path: path.to_string(),
            leaves: leaves
                .into_iter()
                .filter(|k| k.starts_with(&format!("{path}.")))
                .collect(),
        });
    }
    Err(PathError::Unknown {
        path: path.to_string(),
        nearest: nearest_paths(path, &leaves),
        roots: match tree {
            Value::Object(m) => m.keys().cloned().collect(),
            _ => Vec::new(),
        },
    })
}

/// The leaf at `path` of `tree` replaced by `value` (whose type the caller's
/// deserialisation checks).
pub fn set_leaf(tree: &mut Value, path: &str, value: Value) -> Result<(), PathError> {
    check_leaf(tree, path)?;
    *tree.pointer_mut(&pointer(path)).expect("a checked leaf") = value;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leaf_is_set_and_anything_else_is_refused_in_one_wording() {
        let mut tree = serde_json::json!({
            "model": { "laws": { "bonds": { "enabled": true, "strength": 1.0 } } },
            "particles": 500,
            "seed": 1
        });
        set_leaf(&mut tree, "model.laws.bonds.enabled", Value::Bool(false)).unwrap();
        assert_eq!(
            tree["model"]["laws"]["bonds"]["enabled"],
            Value::Bool(false)
        );
        let err = |path: &str| set_leaf(&mut tree.clone(), path, Value::Null).unwrap_err();
        assert_eq!(
            err("model.laws.bonds").to_string(),
            "\"model.laws.bonds\" is a group, not a parameter: name one of its leaves \
             (model.laws.bonds.enabled, model.laws.bonds.strength)"
        );
        let unknown = err("model.laws.bond.enabled").to_string();
        assert!(
            unknown.starts_with(
                "unknown parameter path \"model.laws.bond.enabled\"; nearest known paths: \
                 model.laws.bonds.enabled, "
            ) && unknown.ends_with(" (any leaf of model, particles or seed)"),
            "{unknown}"
        );
        // Through a leaf, and the empty path, are unknown paths too.
        assert!(matches!(err("particles.x"), PathError::Unknown { .. }));
        assert!(matches!(err(""), PathError::Unknown { .. }));
    }
}
