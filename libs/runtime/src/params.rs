//! Typed node parameters: a node declares them as a serde struct whose `Default` holds the
//! defaults and whose fields give names and types; values come from `--params-file` files
//! (the `node_name: ros__parameters: …` format, `/**` for every node) and `-p` overrides,
//! in that order. A misspelt name or a wrong type is an error at start that names it.

use crate::RosArgs;
use serde::{Serialize, de::DeserializeOwned};
use serde_yaml::{Mapping, Value};
use std::path::Path;

/// Parameters every ROS 2 node has, which a node's own parameter struct need not declare:
/// accepted in files and on the command line; [`use_sim_time`] reads the one there is.
pub const STANDARD: &[&str] = &["use_sim_time"];

/// A parameter problem, found at start.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    #[error("cannot read parameter file {path}: {why}")]
    File { path: String, why: String },
    #[error("parameter file {path}: {why}")]
    Format { path: String, why: String },
    #[error("node '{node}': bad parameters: {why}")]
    Invalid { node: String, why: String },
}

/// A parameter value a node does not accept: which parameter, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name} {problem}")]
pub struct InvalidParameter {
    /// The parameter (dotted for a nested one).
    pub name: String,
    /// What is wrong, as it reads after the name: `must be positive, got -1`.
    pub problem: String,
}

impl InvalidParameter {
    /// `name` and what is wrong with its value.
    pub fn new(name: impl Into<String>, problem: impl Into<String>) -> Self {
        InvalidParameter {
            name: name.into(),
            problem: problem.into(),
        }
    }
}

// The checks below name intervals in one notation, `[a, b]`, `(0, b]`, `≥ a`, so every
// node's refusal reads the same.

/// `Ok` when `value` is finite and positive; otherwise `NAME must be positive, got VALUE`.
pub fn require_positive(name: &str, value: f64) -> Result<(), InvalidParameter> {
    check(
        name,
        value.is_finite() && value > 0.0,
        "must be positive",
        value,
    )
}

/// `Ok` when `value` lies in `(0, max]`; otherwise `NAME must be in (0, MAX], got VALUE`.
pub fn require_positive_at_most(name: &str, value: f64, max: f64) -> Result<(), InvalidParameter> {
    let ok = value > 0.0 && value <= max;
    check(name, ok, &format!("must be in (0, {max}]"), value)
}

/// `Ok` when `value` is finite and not negative; otherwise `NAME must be ≥ 0, got VALUE`.
pub fn require_non_negative(name: &str, value: f64) -> Result<(), InvalidParameter> {
    check(
        name,
        value.is_finite() && value >= 0.0,
        "must be ≥ 0",
        value,
    )
}

/// `Ok` when `value` is at least `min`; otherwise `NAME must be ≥ MIN, got VALUE`.
pub fn require_at_least<T: PartialOrd + std::fmt::Display>(
    name: &str,
    value: T,
    min: T,
) -> Result<(), InvalidParameter> {
    let ok = value >= min;
    check(name, ok, &format!("must be ≥ {min}"), value)
}

/// `Ok` when `value` lies in `range`; otherwise `NAME must be in [A, B], got VALUE`.
pub fn require_in<T: PartialOrd + std::fmt::Display>(
    name: &str,
    value: T,
    range: std::ops::RangeInclusive<T>,
) -> Result<(), InvalidParameter> {
    let ok = range.contains(&value);
    let bounds = format!("must be in [{}, {}]", range.start(), range.end());
    check(name, ok, &bounds, value)
}

/// `Ok` when `ok`; otherwise `NAME REQUIREMENT, got VALUE`.
fn check(
    name: &str,
    ok: bool,
    requirement: &str,
    value: impl std::fmt::Display,
) -> Result<(), InvalidParameter> {
    if ok {
        Ok(())
    } else {
        Err(InvalidParameter::new(
            name,
            format!("{requirement}, got {value}"),
        ))
    }
}

/// Why `ros2 param set` was refused ([`Live::check`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamSetError {
    /// The parameter is read at start only.
    #[error(
        "parameter '{name}' cannot change while the node runs (restart it with -p {name}:=…); these can: {dynamic}"
    )]
    Fixed {
        /// The parameter asked for.
        name: String,
        /// The parameters that can change (`none` when none can).
        dynamic: String,
    },
    /// The value does not have the parameter's type.
    #[error("parameter '{name}': {why}")]
    Value {
        /// The parameter (its path, for a nested one).
        name: String,
        /// What serde said.
        why: String,
    },
    /// The value has the right type but the node's checks refuse it.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
}

/// Parameters of a node: serde for names, types and defaults, plus a check of values.
pub trait Parameters: Serialize + DeserializeOwned + Default + Clone + Send + 'static {
    /// Checks values beyond their types (ranges, consistency); the error names the field.
    fn validate(&self) -> Result<(), InvalidParameter> {
        Ok(())
    }

    /// The (top-level) parameters the node applies while it runs (limits, thresholds);
    /// `ros2 param set` on any other is refused.
    fn dynamic() -> &'static [&'static str] {
        &[]
    }
}

/// A node's parameters as they are now: `ros2 param set` on a dynamic parameter changes
/// them (after the same checks as at start) and bumps the version the node polls.
pub struct Live<P> {
    inner: std::sync::Arc<std::sync::Mutex<(P, u64)>>,
}

impl<P> Clone for Live<P> {
    fn clone(&self) -> Self {
        Live {
            inner: self.inner.clone(),
        }
    }
}

impl<P: Parameters> Live<P> {
    /// Live parameters starting at `p`.
    pub fn new(p: P) -> Self {
        Live {
            inner: std::sync::Arc::new(std::sync::Mutex::new((p, 0))),
        }
    }

    /// The current values.
    pub fn get(&self) -> P {
        self.lock().0.clone()
    }

    /// How many changes were applied so far.
    pub fn version(&self) -> u64 {
        self.lock().1
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, (P, u64)> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The parameters with `name` set to `value`, if the node may change it at run time
    /// and the result passes the start-up checks; the error names the parameter.
    pub fn check(
        &self,
        name: &str,
        value: &ros2_client::ParameterValue,
    ) -> Result<P, ParamSetError> {
        let current = self.get();
        // Declaring the parameters at start "sets" each to its value: not a change.
        if flatten(&current)
            .iter()
            .any(|(n, v)| n == name && v == value)
        {
            return Ok(current);
        }
        let top = name.split('.').next().unwrap_or_default();
        if !P::dynamic().contains(&top) {
            return Err(ParamSetError::Fixed {
                name: name.into(),
                dynamic: if P::dynamic().is_empty() {
                    "none".to_string()
                } else {
                    P::dynamic().join(", ")
                },
            });
        }
        let mut v = serde_yaml::to_value(current).map_err(|e| ParamSetError::Value {
            name: name.into(),
            why: e.to_string(),
        })?;
        let mut nested = yaml_of(value);
        for part in name.rsplit('.') {
            let mut m = Mapping::new();
            m.insert(Value::String(part.to_string()), nested);
            nested = Value::Mapping(m);
        }
        merge(&mut v, nested);
        let p: P = serde_path_to_error::deserialize(v).map_err(|e| ParamSetError::Value {
            name: e.path().to_string(),
            why: e.into_inner().to_string(),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Sets `name` to `value` (after [`Live::check`]).
    pub fn set(
        &self,
        name: &str,
        value: &ros2_client::ParameterValue,
    ) -> Result<(), ParamSetError> {
        let p = self.check(name, value)?;
        let mut g = self.lock();
        let changed = serde_yaml::to_value(&p).ok() != serde_yaml::to_value(&g.0).ok();
        if changed {
            g.0 = p;
            g.1 += 1;
        }
        Ok(())
    }
}

/// A ROS 2 parameter value as YAML.
fn yaml_of(v: &ros2_client::ParameterValue) -> Value {
    use ros2_client::ParameterValue as V;
    let seq = |items: Vec<Value>| Value::Sequence(items);
    match v {
        V::NotSet => Value::Null,
        V::Boolean(b) => Value::Bool(*b),
        V::Integer(i) => Value::Number((*i).into()),
        V::Double(d) => Value::Number((*d).into()),
        V::String(s) => Value::String(s.clone()),
        V::ByteArray(a) => seq(a
            .iter()
            .map(|x| Value::Number((*x as u64).into()))
            .collect()),
        V::BooleanArray(a) => seq(a.iter().map(|x| Value::Bool(*x)).collect()),
        V::IntegerArray(a) => seq(a.iter().map(|x| Value::Number((*x).into())).collect()),
        V::DoubleArray(a) => seq(a.iter().map(|x| Value::Number((*x).into())).collect()),
        V::StringArray(a) => seq(a.iter().map(|x| Value::String(x.clone())).collect()),
    }
}

/// Loads a node's parameters: defaults, then each params file, then `-p` overrides.
/// `node_name` is the node's base name and `fq_name` its fully qualified name; a file's
/// section applies if its key is either, or `/**`.
pub fn load<P: Parameters>(
    node_name: &str,
    fq_name: &str,
    args: &RosArgs,
) -> Result<P, ParamError> {
    let invalid = |why: String| ParamError::Invalid {
        node: fq_name.to_string(),
        why,
    };
    let defaults = serde_yaml::to_value(P::default()).map_err(|e| invalid(e.to_string()))?;
    let mut merged = overlay(defaults, node_name, fq_name, args)?;
    if let Value::Mapping(m) = &mut merged {
        for name in STANDARD {
            m.remove(*name);
        }
    }
    // serde_path_to_error names the offending parameter, which serde_yaml alone does not.
    let params: P = serde_path_to_error::deserialize(merged).map_err(|e| {
        let path = e.path().to_string();
        invalid(format!("parameter '{path}': {}", e.into_inner()))
    })?;
    params.validate().map_err(|e| invalid(e.to_string()))?;
    Ok(params)
}

/// `base` with each params file's section for this node, then the `-p` overrides, laid
/// over it.
fn overlay(
    mut merged: Value,
    node_name: &str,
    fq_name: &str,
    args: &RosArgs,
) -> Result<Value, ParamError> {
    for path in &args.params_files {
        let section = file_section(path, node_name, fq_name)?;
        merge(&mut merged, section);
    }
    for (name, value) in &args.params {
        // Dotted names address nested parameters, as in ROS 2.
        let mut nested = value.clone();
        for part in name.rsplit('.') {
            let mut m = Mapping::new();
            m.insert(Value::String(part.to_string()), nested);
            nested = Value::Mapping(m);
        }
        merge(&mut merged, nested);
    }
    Ok(merged)
}

/// ROS's standard `use_sim_time` for this node (files, then `-p`; default false).
pub fn use_sim_time(node_name: &str, fq_name: &str, args: &RosArgs) -> Result<bool, ParamError> {
    let v = overlay(Value::Mapping(Mapping::new()), node_name, fq_name, args)?;
    match v.get("use_sim_time") {
        None => Ok(false),
        Some(Value::Bool(b)) => Ok(*b),
        Some(other) => Err(ParamError::Invalid {
            node: fq_name.to_string(),
            why: format!("parameter 'use_sim_time': expected a boolean, got {other:?}"),
        }),
    }
}

fn file_section(path: &Path, node_name: &str, fq_name: &str) -> Result<Value, ParamError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ParamError::File {
        path: shown.clone(),
        why: e.to_string(),
    })?;
    let doc: Value = serde_yaml::from_str(&text).map_err(|e| ParamError::Format {
        path: shown.clone(),
        why: e.to_string(),
    })?;
    let Value::Mapping(top) = doc else {
        return Err(ParamError::Format {
            path: shown,
            why: "expected a mapping of node names".into(),
        });
    };
    let mut out = Value::Mapping(Mapping::new());
    let fq_without_slash = fq_name.trim_start_matches('/');
    for (key, body) in top {
        let key = key.as_str().unwrap_or_default();
        let applies = key == "/**" || key == node_name || key == fq_name || key == fq_without_slash;
        if !applies {
            continue;
        }
        let params = body
            .get("ros__parameters")
            .cloned()
            .ok_or_else(|| ParamError::Format {
                path: shown.clone(),
                why: format!("section '{key}' has no 'ros__parameters'"),
            })?;
        merge(&mut out, params);
    }
    Ok(out)
}

/// `defaults` with what `over` gives replaced, object by object: a partial JSON configuration
/// file (`wia train --config`) read over today's defaults. The merge is done on JSON values,
/// where an enum is the one-key object `{"variant": {…}}` that stored manifests hold (a YAML
/// value would carry it as a tag that a JSON file cannot write), so a file can set one field
/// of an enum's variant as it sets one field of a struct.
pub fn overlay_on<T: Serialize + DeserializeOwned>(
    defaults: &T,
    over: impl Serialize,
) -> Result<T, serde_json::Error> {
    let mut merged = serde_json::to_value(defaults)?;
    merge_json(&mut merged, serde_json::to_value(over)?);
    serde_json::from_value(merged)
}

/// Overlays `top` on `base`: objects merge key by key, anything else replaces.
fn merge_json(base: &mut serde_json::Value, top: serde_json::Value) {
    use serde_json::Value as J;
    match (base, top) {
        (J::Object(b), J::Object(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(existing) => merge_json(existing, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, t) => *b = t,
    }
}

/// Overlays `top` on `base`: mappings merge key by key, anything else replaces.
fn merge(base: &mut Value, top: Value) {
    match (base, top) {
        (Value::Mapping(b), Value::Mapping(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(existing) => merge(existing, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, t) => *b = t,
    }
}

/// The parameters flattened to ROS 2 parameter values (dotted names), for declaring them
/// on the node so that `ros2 param list/get` see them.
pub fn flatten<P: Serialize>(params: &P) -> Vec<(String, ros2_client::ParameterValue)> {
    use ros2_client::ParameterValue as V;
    fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, V)>) {
        let scalar = |v: &Value| -> Option<V> {
            Some(match v {
                Value::Bool(b) => V::Boolean(*b),
                Value::Number(n) if n.is_i64() || n.is_u64() => {
                    V::Integer(n.as_i64().unwrap_or(i64::MAX))
                }
                Value::Number(n) => V::Double(n.as_f64().unwrap_or(f64::NAN)),
                Value::String(s) => V::String(s.clone()),
                _ => return None,
            })
        };
        match v {
            Value::Mapping(m) => {
                for (k, child) in m {
                    let name = k.as_str().unwrap_or_default();
                    let full = if prefix.is_empty() {
                        name.to_string()
                    } else {
                        format!("{prefix}.{name}")
                    };
                    walk(&full, child, out);
                }
            }
            Value::Sequence(items) => {
                let all = |f: fn(&Value) -> bool| items.iter().all(f);
                let value = if all(|i| i.is_bool()) {
                    V::BooleanArray(items.iter().filter_map(Value::as_bool).collect())
                } else if all(|i| i.is_i64()) {
                    V::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
                } else if all(|i| i.is_number()) {
                    V::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
                } else {
                    V::StringArray(
                        items
                            .iter()
                            .map(|i| i.as_str().unwrap_or_default().to_string())
                            .collect(),
                    )
                };
                out.push((prefix.to_string(), value));
            }
            Value::Null => out.push((prefix.to_string(), V::NotSet)),
            other => {
                if let Some(s) = scalar(other) {
                    out.push((prefix.to_string(), s));
                }
            }
        }
    }
    let mut out = Vec::new();
    if let Ok(v) = serde_yaml::to_value(params) {
        walk("", &v, &mut out);
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde::Deserialize;

    /// A configuration with an enum field, as `TrainConfig` has its task reward.
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(default)]
    struct WithEnum {
        reward: Option<Reward>,
        steps: u64,
    }

    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case")]
    enum Reward {
        Tracking { pose: f64, key_bodies: f64 },
    }

    impl Default for WithEnum {
        fn default() -> Self {
            WithEnum {
                reward: Some(Reward::Tracking {
                    pose: 0.5,
                    key_bodies: 0.15,
                }),
                steps: 10,
            }
        }
    }

    #[test]
    fn overlay_on_sets_one_field_of_an_enum_variant() {
        let over = serde_json::json!({"reward": {"tracking": {"key_bodies": 0.3}}});
        let merged = overlay_on(&WithEnum::default(), over).unwrap();
        assert_eq!(
            merged.reward,
            Some(Reward::Tracking {
                pose: 0.5,
                key_bodies: 0.3
            })
        );
        assert_eq!(merged.steps, 10);
        let other = overlay_on(&WithEnum::default(), serde_json::json!({"reward": null})).unwrap();
        assert_eq!(other.reward, None);
        let bad = overlay_on(&WithEnum::default(), serde_json::json!({"steps": "many"}));
        assert!(bad.unwrap_err().to_string().contains("invalid type"));
    }

    /// Parameters with one run-time (`max_step`, checked) and one start-up-only field: the
    /// runtime's tests of parameter sets use them.
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    pub(crate) struct RunnerParams {
        pub(crate) max_step: f64,
        pub(crate) rate_hz: f64,
    }

    impl Default for RunnerParams {
        fn default() -> Self {
            RunnerParams {
                max_step: 0.2,
                rate_hz: 50.0,
            }
        }
    }

    impl Parameters for RunnerParams {
        fn validate(&self) -> Result<(), InvalidParameter> {
            if self.max_step > 0.0 {
                Ok(())
            } else {
                Err(InvalidParameter::new(
                    "max_step",
                    format!("must be positive, got {}", self.max_step),
                ))
            }
        }
        fn dynamic() -> &'static [&'static str] {
            &["max_step"]
        }
    }

    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct SimParams {
        rate_hz: f64,
        realtime: bool,
        frame: String,
        gains: Gains,
    }
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Gains {
        kp: f64,
        kd: f64,
    }
    impl Default for SimParams {
        fn default() -> Self {
            SimParams {
                rate_hz: 500.0,
                realtime: true,
                frame: "odom".into(),
                gains: Gains::default(),
            }
        }
    }
    impl Default for Gains {
        fn default() -> Self {
            Gains { kp: 100.0, kd: 2.0 }
        }
    }
    impl Parameters for SimParams {
        fn validate(&self) -> Result<(), InvalidParameter> {
            if self.rate_hz <= 0.0 {
                Err(InvalidParameter::new(
                    "rate_hz",
                    format!("must be positive, got {}", self.rate_hz),
                ))
            } else {
                Ok(())
            }
        }
    }

    fn args(line: &str, file: Option<&str>) -> (RosArgs, Option<tempfile::NamedTempFile>) {
        let tmp = file.map(|text| {
            let f = tempfile::NamedTempFile::new().unwrap();
            std::fs::write(f.path(), text).unwrap();
            f
        });
        let mut words: Vec<String> = line.split_whitespace().map(String::from).collect();
        if let Some(f) = &tmp {
            words.push("--params-file".into());
            words.push(f.path().display().to_string());
        }
        let (_, ros) = RosArgs::split(
            std::iter::once("x".to_string())
                .chain(std::iter::once("--ros-args".into()))
                .chain(words),
        )
        .unwrap();
        (ros, tmp)
    }

    #[test]
    fn defaults_then_file_then_overrides() {
        let file = "digit_sim:\n  ros__parameters:\n    rate_hz: 250.0\n    gains: {kp: 50.0}\n/**:\n  ros__parameters:\n    frame: world\nother:\n  ros__parameters:\n    rate_hz: 1.0\n";
        let (a, _f) = args("-p gains.kd:=3.5", Some(file));
        let p: SimParams = load("digit_sim", "/digit_sim", &a).unwrap();
        assert_eq!(
            p,
            SimParams {
                rate_hz: 250.0,
                realtime: true,
                frame: "world".into(),
                gains: Gains { kp: 50.0, kd: 3.5 }
            }
        );
        let flat = flatten(&p);
        assert!(flat.iter().any(|(n, _)| n == "gains.kp"));
    }

    #[test]
    fn misspelt_or_mistyped_or_invalid_values_are_named() {
        let (a, _) = args("-p rate_hx:=1.0", None);
        let e = load::<SimParams>("digit_sim", "/digit_sim", &a)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rate_hx"), "{e}");
        let (a, _) = args("-p realtime:=often", None);
        let e = load::<SimParams>("digit_sim", "/digit_sim", &a)
            .unwrap_err()
            .to_string();
        assert!(e.contains("realtime"), "{e}");
        let (a, _) = args("-p rate_hz:=-5.0", None);
        let e = load::<SimParams>("digit_sim", "/digit_sim", &a)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rate_hz must be positive"), "{e}");
        let (a, _file) = args("", Some("digit_sim: {no_params: 1}"));
        let r = load::<SimParams>("digit_sim", "/digit_sim", &a);
        assert!(matches!(r, Err(ParamError::Format { .. })), "{r:?}");
    }

    #[test]
    fn range_and_sign_checks_name_the_parameter_and_the_value() {
        assert_eq!(require_in("max_queued", 8, 1..=1024), Ok(()));
        assert_eq!(require_in("max_queued", 1024, 1..=1024), Ok(()));
        let e = require_in("max_queued", 0, 1..=1024).unwrap_err();
        assert_eq!(e.to_string(), "max_queued must be in [1, 1024], got 0");
        assert_eq!(require_positive("rate_hz", 0.5), Ok(()));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = require_positive("rate_hz", bad).unwrap_err();
            assert_eq!(e.name, "rate_hz");
            assert!(e.to_string().starts_with("rate_hz must be positive"), "{e}");
        }
        assert_eq!(require_positive_at_most("fps", 1000.0, 1000.0), Ok(()));
        for bad in [0.0, 1000.5, f64::NAN, f64::INFINITY] {
            let e = require_positive_at_most("fps", bad, 1000.0).unwrap_err();
            assert!(
                e.to_string().starts_with("fps must be in (0, 1000], got"),
                "{e}"
            );
        }
        assert_eq!(require_non_negative("blend_s", 0.0), Ok(()));
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let e = require_non_negative("blend_s", bad).unwrap_err();
            assert!(e.to_string().starts_with("blend_s must be ≥ 0, got"), "{e}");
        }
        assert_eq!(require_at_least("top_k", 0, 0), Ok(()));
        let e = require_at_least("max_prompt_tokens", 2, 3).unwrap_err();
        assert_eq!(e.to_string(), "max_prompt_tokens must be ≥ 3, got 2");
        let e = require_in("seconds", f64::NAN, 0.0..=10.0).unwrap_err();
        assert_eq!(e.to_string(), "seconds must be in [0, 10], got NaN");
    }

    #[test]
    fn use_sim_time_is_accepted_everywhere_and_read_apart() {
        let file = "digit_sim:\n  ros__parameters:\n    use_sim_time: true\n    rate_hz: 100.0\n";
        let (a, _f) = args("", Some(file));
        let p: SimParams = load("digit_sim", "/digit_sim", &a).unwrap();
        assert_eq!(p.rate_hz, 100.0);
        assert!(use_sim_time("digit_sim", "/digit_sim", &a).unwrap());
        let (a, _) = args("-p use_sim_time:=false", None);
        load::<SimParams>("digit_sim", "/digit_sim", &a).unwrap();
        assert!(!use_sim_time("digit_sim", "/digit_sim", &a).unwrap());
        let (a, _) = args("-p use_sim_time:=sometimes", None);
        let e = use_sim_time("digit_sim", "/digit_sim", &a).unwrap_err();
        assert!(e.to_string().contains("use_sim_time"), "{e}");
        // A key the node does not know in a file is an error naming it.
        let (a, _f) = args(
            "",
            Some("digit_sim:\n  ros__parameters:\n    rate_hx: 1.0\n"),
        );
        let e = load::<SimParams>("digit_sim", "/digit_sim", &a).unwrap_err();
        assert!(e.to_string().contains("rate_hx"), "{e}");
    }

    #[test]
    fn only_dynamic_parameters_change_at_run_time_and_with_the_same_checks() {
        use ros2_client::ParameterValue as V;
        let live = Live::new(RunnerParams::default());
        let e = live.set("rate_hz", &V::Double(10.0)).unwrap_err();
        assert!(matches!(&e, ParamSetError::Fixed { name, .. } if name == "rate_hz"));
        let e = e.to_string();
        assert!(e.contains("rate_hz") && e.contains("cannot change"), "{e}");
        let e = live.set("max_step", &V::Double(-1.0)).unwrap_err();
        assert_eq!(
            e,
            ParamSetError::Invalid(InvalidParameter::new(
                "max_step",
                "must be positive, got -1"
            ))
        );
        assert!(e.to_string().contains("max_step must be positive"), "{e}");
        let e = live.set("max_step", &V::String("big".into())).unwrap_err();
        assert!(
            matches!(&e, ParamSetError::Value { name, .. } if name == "max_step"),
            "{e}"
        );
        assert_eq!(live.version(), 0);
        live.set("max_step", &V::Double(0.5)).unwrap();
        assert_eq!(live.get().max_step, 0.5);
        assert_eq!(live.get().rate_hz, 50.0);
        assert_eq!(live.version(), 1);
    }
}
