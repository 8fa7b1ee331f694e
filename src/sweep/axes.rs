//! Spec axes: any leaf of `model`, `protocol` or `particles` swept over a list
//! of values, as a cartesian product of axis groups (a single axis, or a `zip`
//! group whose axes move together). Each point of the product is a
//! [`Variant`]: the scene (model, protocol, N) that its jobs share.
//!
//! ```json
//! "axes": {
//!   "protocol.dt_factor": [0.01, 0.02, 0.04],
//!   "zip": { "particles": [250, 500], "protocol.skin_d": [0.05, 0.04] }
//! }
//! ```
//! The axes keep the order in which the spec writes them: the first variant
//! takes the first value of every axis (the reference of `sweep compare` by
//! default), and the last axis varies fastest. Every value is validated as if
//! it were written in the spec, and errors carry the JSON path of the axis.
//!
//! `axes` may also be a list of such objects: the union of their products, in
//! order, where a scene that two of them make is one variant (the first's
//! label). An empty object is the spec's own scene, labelled `base`:
//! ```json
//! "axes": [ {}, { "model.laws.friction.enabled": [false] }, { "protocol.skin_d": [0.02, 0.1] } ]
//! ```

use std::fmt;

use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use super::path::{check_leaf, set_leaf};
use crate::engine::params::{JobParams, ModelParams, Protocol};

/// The `axes` of a spec: one object of axes (entries in the order written),
/// or a list of them whose products are joined.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Axes {
    pub sets: Vec<Vec<(String, Value)>>,
    /// Written as a list of objects (else as one object).
    pub list: bool,
}

impl Axes {
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// The JSON path of set `k` in the spec.
    fn set_path(&self, k: usize) -> String {
        if self.list {
            format!("axes[{k}]")
        } else {
            "axes".into()
        }
    }
}

/// A JSON object kept as its entries in order.
struct Entries(Vec<(String, Value)>);

impl Serialize for Entries {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Ordered;
        impl<'de> Visitor<'de> for Ordered {
            type Value = Entries;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object mapping parameter paths to lists of values")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Entries, A::Error> {
                let mut entries = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Value>()? {
                    if entries.iter().any(|(e, _): &(String, Value)| *e == k) {
                        return Err(serde::de::Error::custom(format!(
                            "axis {k:?} is given twice"
                        )));
                    }
                    entries.push((k, v));
                }
                Ok(Entries(entries))
            }
        }
        d.deserialize_map(Ordered)
    }
}

impl Serialize for Axes {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.list {
            use serde::ser::SerializeSeq;
            let mut seq = s.serialize_seq(Some(self.sets.len()))?;
            for set in &self.sets {
                seq.serialize_element(&Entries(set.clone()))?;
            }
            seq.end()
        } else {
            Entries(self.sets.first().cloned().unwrap_or_default()).serialize(s)
        }
    }
}

impl<'de> Deserialize<'de> for Axes {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            One(Entries),
            Many(Vec<Entries>),
        }
        match Form::deserialize(d).map_err(|_| {
            serde::de::Error::custom(
                "must be an object mapping parameter paths to lists of values, or a list of such objects",
            )
        })? {
            Form::One(e) if e.0.is_empty() => Ok(Axes::default()),
            Form::One(e) => Ok(Axes {
                sets: vec![e.0],
                list: false,
            }),
            Form::Many(v) => Ok(Axes {
                sets: v.into_iter().map(|e| e.0).collect(),
                list: true,
            }),
        }
    }
}

/// One swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted path of the leaf, e.g. `protocol.dt_factor`.
    pub path: String,
    /// JSON path of the axis in the spec, for messages, e.g. `axes["particles"]`.
    pub spec_path: String,
    pub values: Vec<Value>,
    /// Short name in variant labels (`dt_factor`, `bonds`).
    pub short: String,
}

/// Axes that move together (a `zip` group), or a single axis.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisGroup {
    pub axes: Vec<Axis>,
}

impl AxisGroup {
    fn len(&self) -> usize {
        self.axes[0].values.len()
    }
}

/// What an axis error says: the JSON path in the spec and the message.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisError {
    pub path: String,
    pub message: String,
}

fn err(path: impl Into<String>, message: impl Into<String>) -> AxisError {
    AxisError {
        path: path.into(),
        message: message.into(),
    }
}

/// The scene a variant fixes: everything of a job but its rate and seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub model: ModelParams,
    pub protocol: Protocol,
    pub particles: usize,
}

/// One point of the axes' product.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Position in the product (0: the first value of every axis).
    pub index: usize,
    /// Readable label, `dt_factor=0.02 bonds=false`; empty without axes.
    pub label: String,
    /// (leaf path, value) of each axis, in axis order.
    pub assignments: Vec<(String, Value)>,
    pub scene: Scene,
}

/// Every leaf path of a scene (`model.material.poisson_ratio`, `particles`, …).
pub fn leaf_paths(scene: &Scene) -> Vec<String> {
    super::path::leaf_paths(&serde_json::to_value(scene).expect("scene serialises"))
}

/// The value of a variant's leaf in label form: numbers and booleans as
/// JSON writes them, strings without quotes.
fn label_value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Short names for labels: the field name (the law's name for `…enabled`),
/// lengthened by parent segments until no two axes share one.
fn short_names(paths: &[String]) -> Vec<String> {
    let segments: Vec<Vec<&str>> = paths
        .iter()
        .map(|p| {
            let mut s: Vec<&str> = p.split('.').collect();
            if s.len() > 1 && s.last() == Some(&"enabled") {
                s.pop();
            }
            s
        })
        .collect();
    let mut depth = vec![1usize; paths.len()];
    loop {
        let names: Vec<String> = segments
            .iter()
            .zip(&depth)
            .map(|(s, &k)| s[s.len() - k.min(s.len())..].join("."))
            .collect();
        let mut changed = false;
        for i in 0..names.len() {
            let clash = (0..names.len()).any(|j| j != i && names[j] == names[i]);
            if clash && depth[i] < segments[i].len() {
                depth[i] += 1;
                changed = true;
            }
        }
        if !changed {
            return names;
        }
    }
}

/// JSON path of an axis key inside a set of axes (or inside a zip group).
fn axis_spec_path(set: &str, group: Option<usize>, zip_is_list: bool, key: &str) -> String {
    match group {
        None => format!("{set}[{key:?}]"),
        Some(g) if zip_is_list => format!("{set}.zip[{g}][{key:?}]"),
        Some(_) => format!("{set}.zip[{key:?}]"),
    }
}

/// Every axis of every set, for checks that look at all of them.
pub fn groups(axes: &Axes, base: &Scene) -> Result<Vec<AxisGroup>, AxisError> {
    let mut out = Vec::new();
    for k in 0..axes.sets.len() {
        out.extend(set_groups(axes, k, base)?);
    }
    Ok(out)
}

/// One axis as the spec writes it, before its short name is known.
struct WrittenAxis {
    path: String,
    spec_path: String,
    values: Vec<Value>,
}

/// The base scene, whose leaves an axis path must name.
struct Leaves {
    scene: Value,
}

impl Leaves {
    fn of(base: &Scene) -> Self {
        Leaves {
            scene: serde_json::to_value(base).expect("scene serialises"),
        }
    }

    /// Ok when `path` is a leaf; else an error at `spec_path` naming the
    /// leaves of the group it names, or the nearest known paths.
    fn check(&self, spec_path: &str, path: &str) -> Result<(), AxisError> {
        check_leaf(&self.scene, path).map_err(|e| err(spec_path, e.to_string()))
    }

    /// The axis of leaf `path` with the values `v` (a non-empty list).
    fn axis(&self, spec_path: String, path: &str, v: &Value) -> Result<WrittenAxis, AxisError> {
        self.check(&spec_path, path)?;
        let values = match v {
            Value::Array(a) if a.is_empty() => {
                return Err(err(spec_path, "must list at least one value, got []"))
            }
            Value::Array(a) => a.clone(),
            other => {
                return Err(err(
                    spec_path,
                    format!("must be a list of values, got {other}"),
                ))
            }
        };
        Ok(WrittenAxis {
            path: path.to_string(),
            spec_path,
            values,
        })
    }
}

/// The objects of a `zip` entry (one object, or a list of them).
struct ZipObjects<'a> {
    objects: Vec<&'a serde_json::Map<String, Value>>,
    /// Written as a list.
    is_list: bool,
}

fn zip_objects<'a>(set: &str, value: &'a Value) -> Result<ZipObjects<'a>, AxisError> {
    match value {
        Value::Object(m) => Ok(ZipObjects {
            objects: vec![m],
            is_list: false,
        }),
        Value::Array(a) => {
            let mut v = Vec::new();
            for (g, x) in a.iter().enumerate() {
                match x {
                    Value::Object(m) => v.push(m),
                    other => {
                        return Err(err(
                            format!("{set}.zip[{g}]"),
                            format!("must be an object of axes that move together, got {other}"),
                        ))
                    }
                }
            }
            Ok(ZipObjects {
                objects: v,
                is_list: true,
            })
        }
        other => Err(err(
            format!("{set}.zip"),
            format!(
                "must be an object of axes that move together (or a list of them), got {other}"
            ),
        )),
    }
}

/// The groups of a `zip` entry: each non-empty, its axes known leaves with
/// as many values as its first.
fn zip_groups(
    set: &str,
    value: &Value,
    leaves: &Leaves,
) -> Result<Vec<Vec<WrittenAxis>>, AxisError> {
    let ZipObjects { objects, is_list } = zip_objects(set, value)?;
    let mut groups = Vec::new();
    for (g, m) in objects.into_iter().enumerate() {
        if m.is_empty() {
            return Err(err(
                if is_list {
                    format!("{set}.zip[{g}]")
                } else {
                    format!("{set}.zip")
                },
                "must hold at least one axis, got {}",
            ));
        }
        let mut group = Vec::new();
        for (path, v) in m {
            group.push(leaves.axis(axis_spec_path(set, Some(g), is_list, path), path, v)?);
        }
        let n = group[0].values.len();
        if let Some(a) = group.iter().find(|a| a.values.len() != n) {
            return Err(err(
                a.spec_path.clone(),
                format!(
                    "must list as many values as {} ({n}) in a zip group, got {}",
                    group[0].spec_path,
                    a.values.len()
                ),
            ));
        }
        groups.push(group);
    }
    Ok(groups)
}

/// An error at the second axis of a set that sweeps a path an earlier one does.
fn no_path_twice(groups: &[Vec<WrittenAxis>]) -> Result<(), AxisError> {
    let all: Vec<&WrittenAxis> = groups.iter().flatten().collect();
    for (i, a) in all.iter().enumerate() {
        if let Some(b) = all[..i].iter().find(|b| b.path == a.path) {
            return Err(err(
                a.spec_path.clone(),
                format!("sweeps {:?}, which {} already sweeps", a.path, b.spec_path),
            ));
        }
    }
    Ok(())
}

/// The groups with the short names of their axes (unique over the set).
fn named_groups(groups: Vec<Vec<WrittenAxis>>) -> Vec<AxisGroup> {
    let paths: Vec<String> = groups.iter().flatten().map(|a| a.path.clone()).collect();
    let mut shorts = short_names(&paths).into_iter();
    groups
        .into_iter()
        .map(|group| AxisGroup {
            axes: group
                .into_iter()
                .map(|a| Axis {
                    path: a.path,
                    spec_path: a.spec_path,
                    values: a.values,
                    short: shorts.next().expect("one short name per axis"),
                })
                .collect(),
        })
        .collect()
}

/// Check the shape of set `k` of `axes` against the scene's leaves: known
/// leaf paths, non-empty lists, zip groups of equal length, no path twice.
fn set_groups(axes: &Axes, set_index: usize, base: &Scene) -> Result<Vec<AxisGroup>, AxisError> {
    let set = axes.set_path(set_index);
    let leaves = Leaves::of(base);
    let mut groups: Vec<Vec<WrittenAxis>> = Vec::new();
    for (key, value) in &axes.sets[set_index] {
        if key == "zip" {
            groups.extend(zip_groups(&set, value, &leaves)?);
        } else {
            let spec_path = axis_spec_path(&set, None, false, key);
            groups.push(vec![leaves.axis(spec_path, key, value)?]);
        }
    }
    no_path_twice(&groups)?;
    Ok(named_groups(groups))
}

/// serde's words for a type mismatch, in the spec's own terms.
pub fn plain_type_message(message: &str) -> String {
    // serde: "invalid type: string \"120\", expected usize"
    let Some(rest) = message.strip_prefix("invalid type: ") else {
        if let Some(rest) = message.strip_prefix("invalid value: ") {
            if let Some((found, expected)) = rest.split_once(", expected ") {
                return format!("must be {}, got {found}", plain_expected(expected));
            }
        }
        return message.to_string();
    };
    match rest.split_once(", expected ") {
        Some((found, expected)) => format!("must be {}, got {found}", plain_expected(expected)),
        None => message.to_string(),
    }
}

fn plain_expected(expected: &str) -> String {
    match expected {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number >= 0".into(),
        "i64" | "i32" => "a whole number".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" => "true or false".into(),
        "a string" => "a string".into(),
        other => other.to_string(),
    }
}

/// Every variant of `axes` over the base scene, each validated as a spec
/// value would be. Without axes: one variant, the base, with an empty label.
pub fn variants(axes: &Axes, base: &Scene) -> Result<Vec<Variant>, AxisError> {
    if axes.is_empty() {
        return Ok(vec![Variant {
            index: 0,
            label: String::new(),
            assignments: Vec::new(),
            scene: base.clone(),
        }]);
    }
    let mut out: Vec<Variant> = Vec::new();
    for k in 0..axes.sets.len() {
        for v in set_variants(axes, k, base)? {
            // A scene that an earlier set made is that set's variant.
            if out.iter().any(|o| o.scene == v.scene) {
                continue;
            }
            if out.len() == MAX_VARIANTS {
                return Err(err(
                    "axes",
                    format!("must make at most {MAX_VARIANTS} variants"),
                ));
            }
            out.push(Variant {
                index: out.len(),
                ..v
            });
        }
    }
    Ok(out)
}

/// The number of points of the product of `groups` (at most MAX_VARIANTS;
/// else an error at `set`).
fn product_size(groups: &[AxisGroup], set: &str) -> Result<usize, AxisError> {
    groups
        .iter()
        .try_fold(1usize, |acc, g| acc.checked_mul(g.len()))
        .filter(|&t| t <= MAX_VARIANTS)
        .ok_or_else(|| err(set, format!("must make at most {MAX_VARIANTS} variants")))
}

/// The value index of each group at point `index` of the product: mixed
/// radix, the last group fastest.
fn picks(index: usize, groups: &[AxisGroup]) -> Vec<usize> {
    let mut rest = index;
    let mut picks = vec![0usize; groups.len()];
    for (g, group) in groups.iter().enumerate().rev() {
        picks[g] = rest % group.len();
        rest /= group.len();
    }
    picks
}

/// What a point of the product assigns: (leaf, value) per axis, its label,
/// and the JSON path in the spec of each value.
struct Point {
    assignments: Vec<(String, Value)>,
    label: String,
    sources: Vec<String>,
}

impl Point {
    /// Where in the spec an error at parameter `path` points: the axis value
    /// that set it, else the set and the variant's label.
    fn source_of(&self, path: &str, set: &str) -> String {
        self.assignments
            .iter()
            .position(|(p, _)| p == path)
            .map(|m| self.sources[m].clone())
            .unwrap_or_else(|| format!("{set} (variant {:?})", self.label))
    }
}

/// The scene (as JSON) and the point of the product that `picks` choose.
fn assign(base: &Value, groups: &[AxisGroup], picks: &[usize]) -> (Value, Point) {
    let mut value = base.clone();
    let mut assignments = Vec::new();
    let mut label = Vec::new();
    let mut sources = Vec::new();
    for (group, &k) in groups.iter().zip(picks) {
        for axis in &group.axes {
            set_leaf(&mut value, &axis.path, axis.values[k].clone()).expect("a checked leaf");
            assignments.push((axis.path.clone(), axis.values[k].clone()));
            label.push(format!("{}={}", axis.short, label_value(&axis.values[k])));
            sources.push(format!("{}[{k}]", axis.spec_path));
        }
    }
    let point = Point {
        assignments,
        label: label.join(" "),
        sources,
    };
    (value, point)
}

/// The scene of a point, read and validated as a spec's would be (errors at
/// the axis value responsible).
fn scene_of(value: Value, point: &Point, set: &str) -> Result<Scene, AxisError> {
    let scene: Scene = match serde_path_to_error::deserialize(value) {
        Ok(s) => s,
        Err(e) => {
            let path = e.path().to_string();
            let message = plain_type_message(&e.into_inner().to_string());
            return Err(err(
                point.source_of(&path, set),
                format!("{path}: {message}"),
            ));
        }
    };
    let probe = JobParams {
        model: scene.model.clone(),
        protocol: scene.protocol.clone(),
        particles: scene.particles,
        strain_per_step: 1e-6,
        seed: 1,
    };
    if let Err(e) = probe.validate() {
        return Err(err(
            point.source_of(&e.path, set),
            format!("{}: must be {}, got {}", e.path, e.expected, e.found),
        ));
    }
    Ok(scene)
}

/// The variants of set `k` of `axes`: the product of its axis groups.
fn set_variants(axes: &Axes, set_index: usize, base: &Scene) -> Result<Vec<Variant>, AxisError> {
    let groups = set_groups(axes, set_index, base)?;
    if groups.is_empty() {
        return Ok(vec![Variant {
            index: 0,
            label: "base".into(),
            assignments: Vec::new(),
            scene: base.clone(),
        }]);
    }
    let set = axes.set_path(set_index);
    let base_value = serde_json::to_value(base).expect("scene serialises");
    let total = product_size(&groups, &set)?;
    let mut out: Vec<Variant> = Vec::with_capacity(total);
    for index in 0..total {
        let (value, point) = assign(&base_value, &groups, &picks(index, &groups));
        let scene = scene_of(value, &point, &set)?;
        if let Some(other) = out.iter().find(|v| v.scene == scene) {
            return Err(err(
                set,
                format!(
                    "variants {:?} and {:?} give the same parameters (an axis lists one value twice?)",
                    other.label, point.label
                ),
            ));
        }
        out.push(Variant {
            index,
            label: point.label,
            assignments: point.assignments,
            scene,
        });
    }
    Ok(out)
}

/// The most variants one spec may make.
pub const MAX_VARIANTS: usize = 10_000;

/// Axis paths that change the time step in seconds: dt = dt_factor · T, with
/// T = (m/(E d))^½ set by the material.
pub const TIME_STEP_PATHS: [&str; 4] = [
    "protocol.dt_factor",
    "model.material.young_modulus_gpa",
    "model.material.density_kg_m3",
    "model.material.diameter_nm",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::path::nearest_paths;

    fn base() -> Scene {
        Scene {
            model: ModelParams::default(),
            protocol: Protocol::default(),
            particles: 100,
        }
    }

    fn axes(json: &str) -> Axes {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn product_keeps_the_written_order_last_axis_fastest() {
        let v = variants(
            &axes(r#"{"protocol.dt_factor": [0.01, 0.02], "model.laws.bonds.enabled": [true, false]}"#),
            &base(),
        )
        .unwrap();
        let labels: Vec<&str> = v.iter().map(|v| v.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "dt_factor=0.01 bonds=true",
                "dt_factor=0.01 bonds=false",
                "dt_factor=0.02 bonds=true",
                "dt_factor=0.02 bonds=false"
            ]
        );
        assert_eq!(v[3].scene.protocol.dt_factor, 0.02);
        assert!(!v[3].scene.model.laws.bonds.enabled);
    }

    #[test]
    fn a_list_of_sets_is_their_union_with_shared_scenes_merged() {
        let v = variants(
            &axes(
                r#"[{}, {"protocol.skin_d": [0.05, 0.1]}, {"protocol.dt_factor": [0.04, 0.02]}]"#,
            ),
            &base(),
        )
        .unwrap();
        let labels: Vec<&str> = v.iter().map(|v| v.label.as_str()).collect();
        assert_eq!(labels, ["base", "skin_d=0.1", "dt_factor=0.02"]);
        assert_eq!(v[2].index, 2);
        let e = variants(&axes(r#"[{}, {"protocol.dt": [1]}]"#), &base()).unwrap_err();
        assert_eq!(e.path, "axes[1][\"protocol.dt\"]");
    }

    #[test]
    fn zip_moves_together() {
        let v = variants(
            &axes(r#"{"zip": {"particles": [250, 500], "protocol.skin_d": [0.05, 0.04]}}"#),
            &base(),
        )
        .unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[1].scene.particles, 500);
        assert_eq!(v[1].scene.protocol.skin_d, 0.04);
        assert_eq!(v[1].label, "particles=500 skin_d=0.04");
    }

    #[test]
    fn clashing_short_names_are_lengthened() {
        let v = variants(
            &axes(r#"{"model.laws.hamaker.enabled": [true, false], "model.laws.bonds.enabled": [true]}"#),
            &base(),
        )
        .unwrap();
        assert_eq!(v[1].label, "hamaker=false bonds=true");
        assert_eq!(
            short_names(&["a.x.enabled".into(), "b.x.enabled".into()]),
            ["a.x", "b.x"]
        );
    }

    #[test]
    fn unknown_paths_name_the_nearest() {
        let e = variants(&axes(r#"{"protocol.dt": [0.01]}"#), &base()).unwrap_err();
        assert!(e.message.contains("protocol.dt_factor"), "{e:?}");
        let e = variants(&axes(r#"{"model.laws.bonds": [1]}"#), &base()).unwrap_err();
        assert!(e.message.contains("model.laws.bonds.strength_gpa"), "{e:?}");
        let known = leaf_paths(&base());
        assert_eq!(
            nearest_paths("protocol.dt_factr", &known)[0],
            "protocol.dt_factor"
        );
        assert_eq!(
            nearest_paths("model.material.young_modulus", &known)[0],
            "model.material.young_modulus_gpa"
        );
    }

    #[test]
    fn values_are_validated_with_the_axis_path() {
        let e = variants(&axes(r#"{"protocol.dt_factor": [0.01, -1]}"#), &base()).unwrap_err();
        assert_eq!(e.path, "axes[\"protocol.dt_factor\"][1]");
        assert!(e.message.contains("(0, 10]"), "{e:?}");
        let e = variants(&axes(r#"{"particles": [100, "120"]}"#), &base()).unwrap_err();
        assert_eq!(e.path, "axes[\"particles\"][1]");
        assert!(e.message.contains("a whole number"), "{e:?}");
        let e = variants(&axes(r#"{"particles": [100, 100]}"#), &base()).unwrap_err();
        assert!(e.message.contains("same parameters"), "{e:?}");
    }

    #[test]
    fn the_initial_structure_is_an_axis() {
        use crate::engine::params::InitialStructure;
        let v = variants(
            &axes(r#"{"protocol.initial_structure": ["tree", "rsa"]}"#),
            &base(),
        )
        .unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(
            v[0].scene.protocol.initial_structure,
            InitialStructure::Tree
        );
        assert_eq!(v[1].scene.protocol.initial_structure, InitialStructure::Rsa);
        assert_eq!(v[1].label, "initial_structure=rsa");
        let e = variants(
            &axes(r#"{"protocol.initial_structure": ["lattice"]}"#),
            &base(),
        )
        .unwrap_err();
        assert_eq!(e.path, "axes[\"protocol.initial_structure\"][0]");
        assert!(
            e.message.contains("tree") && e.message.contains("rsa"),
            "{e:?}"
        );
        // RSA jams at 0.547: a denser start is refused with the reason.
        let e = variants(
            &axes(r#"{"zip": {"protocol.initial_structure": ["rsa"], "protocol.initial_density": [0.6]}}"#),
            &base(),
        )
        .unwrap_err();
        assert!(e.message.contains("jams"), "{e:?}");
    }
}
