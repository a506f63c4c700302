//! Job parameters: what `tetto reprocess --params` and `tetto.reprocess*(..., params)`
//! may set on a job (`tetto.job.params`), checked where they enter.
//!
//! [`JobParams`] is the whole set with its defaults; a job stores only its overrides (a
//! JSON object with some of the keys), and the worker reconstructs with the defaults
//! plus those. [`keys`] lists every key with its type and range, derived from the Rust
//! types; migration V6 writes the same list into `tetto.job_param_key`, which the SQL
//! functions check against, and `tests/job_params.rs` fails when the two differ.
//!
//! A bad value or an unknown key is refused with one line naming the key and what it
//! allows, the same from Rust and from SQL:
//! `job parameters: unknown key "base_mod" (allowed: base_mode, recon)`.

use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::recon;
use crate::terrain::BaseMode;

/// Everything a job can be told. Missing keys take their defaults.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JobParams {
    /// How the base is placed on the terrain.
    pub base_mode: BaseMode,
    /// Reconstruction parameters.
    pub recon: recon::Params,
}

/// A refused parameter set: one line naming the key and what it allows.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("job parameters: {0}")]
pub struct ParamError(String);

impl JobParams {
    /// The effective parameters of a job from its stored overrides (`None`: defaults).
    ///
    /// # Errors
    /// An unknown key, a value of the wrong type or out of range.
    pub fn from_overrides(overrides: Option<&Value>) -> Result<JobParams, ParamError> {
        let Some(v) = overrides else {
            return Ok(JobParams::default());
        };
        check(v)?;
        // `check` refuses everything serde would; this error is a safety net.
        serde_json::from_value(v.clone()).map_err(|e| ParamError(e.to_string()))
    }

    /// Short, stable hash of the effective parameters (`building.params_hash`): the
    /// same for `{}` and for overrides that repeat a default.
    pub fn hash(&self) -> String {
        // Through `Value`, whose objects keep their keys sorted.
        let text = serde_json::to_value(self).map_or_else(|e| e.to_string(), |v| v.to_string());
        hex::encode(&Sha256::digest(text.as_bytes())[..8])
    }
}

/// The kind of value a key takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyType {
    Object,
    /// One of [`ParamKey::allowed`].
    String,
    /// A finite number.
    Number,
    /// A whole number.
    Integer,
}

impl KeyType {
    /// The name in `tetto.job_param_key.type`.
    pub fn as_str(self) -> &'static str {
        match self {
            KeyType::Object => "object",
            KeyType::String => "string",
            KeyType::Number => "number",
            KeyType::Integer => "integer",
        }
    }
}

/// One key of the parameters, as `tetto.job_param_key` holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamKey {
    /// Dotted path from the top: `base_mode`, `recon.knn`.
    pub path: String,
    pub kind: KeyType,
    /// The values a string key allows; empty for the others.
    pub allowed: Vec<String>,
    /// Smallest value of a numeric key.
    pub minimum: Option<f64>,
    /// Whether `minimum` itself is refused (the value must be above it).
    pub exclusive_minimum: bool,
    /// Largest value of a numeric key.
    pub maximum: Option<f64>,
}

impl ParamKey {
    /// What the key takes, as error messages say it: `a number > 0`.
    pub fn expected(&self) -> String {
        let range = match (self.minimum, self.exclusive_minimum, self.maximum) {
            (Some(lo), false, Some(hi)) => format!(" from {lo} to {hi}"),
            (Some(lo), true, Some(hi)) => format!(" > {lo} and <= {hi}"),
            (Some(lo), true, None) => format!(" > {lo}"),
            (Some(lo), false, None) => format!(" >= {lo}"),
            (None, _, Some(hi)) => format!(" <= {hi}"),
            (None, _, None) => String::new(),
        };
        match self.kind {
            KeyType::Object => "an object".into(),
            KeyType::String => format!("one of {}", self.allowed.join(", ")),
            KeyType::Number => format!("a number{range}"),
            KeyType::Integer => format!("a whole number{range}"),
        }
    }

    /// The dotted path of the object this key is in (`""` at the top).
    fn parent(&self) -> &str {
        self.path.rsplit_once('.').map_or("", |(p, _)| p)
    }

    fn name(&self) -> &str {
        self.path.rsplit_once('.').map_or(&self.path, |(_, n)| n)
    }
}

/// Largest whole number a parameter takes: counts beyond it are no building's.
pub const MAX_INTEGER: f64 = i32::MAX as f64;

/// Reconstruction parameters that must be above zero (a neighbourhood, a tolerance or
/// a budget of zero cannot work); the other numbers may be zero.
const POSITIVE: &[&str] = &[
    "recon.thin_above_density",
    "recon.max_points",
    "recon.knn",
    "recon.plane_epsilon_m",
    "recon.plane_normal_angle_deg",
    "recon.residual_cap_m",
    "recon.ilp_time_limit_s",
];

/// Reconstruction parameters that are shares or quantiles, from 0 to 1.
const FRACTIONS: &[&str] = &["recon.flat_roof_quantile", "recon.open_min_ground_share"];

/// Every key, sorted by path (byte order), derived from [`JobParams::default`]: objects
/// from nested structs, numbers and whole numbers from the fields' types, strings from
/// the enums' names.
pub fn keys() -> Vec<ParamKey> {
    let mut out = Vec::new();
    match serde_json::to_value(JobParams::default()) {
        Ok(Value::Object(top)) => collect_keys("", &top, &mut out),
        other => unreachable!("JobParams serializes to an object, not {other:?}"),
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

fn collect_keys(prefix: &str, obj: &serde_json::Map<String, Value>, out: &mut Vec<ParamKey>) {
    for (name, v) in obj {
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let mut key = ParamKey {
            path: path.clone(),
            kind: KeyType::Object,
            allowed: Vec::new(),
            minimum: None,
            exclusive_minimum: false,
            maximum: None,
        };
        match v {
            Value::Object(inner) => collect_keys(&path, inner, out),
            Value::String(_) => {
                key.kind = KeyType::String;
                key.allowed = string_values(&path);
            }
            Value::Number(n) => {
                key.kind = if n.is_f64() {
                    KeyType::Number
                } else {
                    KeyType::Integer
                };
                let positive = POSITIVE.contains(&path.as_str());
                // A positive whole number is one from 1.
                key.minimum = Some(if positive && key.kind == KeyType::Integer {
                    1.0
                } else {
                    0.0
                });
                key.exclusive_minimum = positive && key.kind == KeyType::Number;
                key.maximum = if FRACTIONS.contains(&path.as_str()) {
                    Some(1.0)
                } else if key.kind == KeyType::Integer {
                    Some(MAX_INTEGER)
                } else {
                    None
                };
            }
            other => unreachable!("parameter {path} has no key type for {other}"),
        }
        out.push(key);
    }
}

/// The names a string parameter allows.
fn string_values(path: &str) -> Vec<String> {
    match path {
        "base_mode" => BaseMode::ALL
            .iter()
            .map(|m| m.as_str().to_string())
            .collect(),
        other => unreachable!("string parameter {other} has no list of allowed values"),
    }
}

/// Checks overrides against [`keys`]: an object whose keys are known and whose values
/// have the right type and range.
///
/// # Errors
/// The first problem found, keys in byte order, depth first.
pub fn check(v: &Value) -> Result<(), ParamError> {
    check_object("", v, &keys())
}

fn check_object(prefix: &str, v: &Value, keys: &[ParamKey]) -> Result<(), ParamError> {
    let Value::Object(obj) = v else {
        return Err(ParamError(match prefix {
            "" => format!("must be an object, got {v}"),
            p => format!("{p} must be an object, got {v}"),
        }));
    };
    let mut names: Vec<&String> = obj.keys().collect();
    names.sort();
    for name in names {
        let value = &obj[name];
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let Some(key) = keys.iter().find(|k| k.path == path) else {
            let allowed: Vec<&str> = keys
                .iter()
                .filter(|k| k.parent() == prefix)
                .map(ParamKey::name)
                .collect();
            return Err(ParamError(format!(
                "unknown key {} (allowed: {})",
                Value::String(path),
                allowed.join(", ")
            )));
        };
        if key.kind == KeyType::Object {
            check_object(&path, value, keys)?;
        } else if !fits(key, value) {
            return Err(ParamError(format!(
                "{path} must be {}, got {value}",
                key.expected()
            )));
        }
    }
    Ok(())
}

/// Whether a leaf value has the key's type and range.
fn fits(key: &ParamKey, v: &Value) -> bool {
    let number = match (key.kind, v) {
        (KeyType::String, Value::String(s)) => return key.allowed.contains(s),
        (KeyType::Number, Value::Number(n)) => n.as_f64(),
        (KeyType::Integer, Value::Number(n)) if !n.is_f64() => n.as_f64(),
        _ => None,
    };
    number.is_some_and(|x| {
        x.is_finite()
            && key.minimum.is_none_or(|lo| {
                if key.exclusive_minimum {
                    x > lo
                } else {
                    x >= lo
                }
            })
            && key.maximum.is_none_or(|hi| x <= hi)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn refused(v: Value) -> String {
        match JobParams::from_overrides(Some(&v)) {
            Err(e) => e.to_string(),
            Ok(p) => panic!("{v} accepted as {p:?}"),
        }
    }

    #[test]
    fn the_issues_examples_are_refused_with_one_line_naming_the_key() {
        assert_eq!(
            refused(json!({"recon": {"plane_epsilon_m": "abc"}})),
            r#"job parameters: recon.plane_epsilon_m must be a number > 0, got "abc""#
        );
        assert_eq!(
            refused(json!({"base_mod": "flat-min"})),
            r#"job parameters: unknown key "base_mod" (allowed: base_mode, recon)"#
        );
        assert_eq!(
            refused(json!({"base_mode": "flat"})),
            r#"job parameters: base_mode must be one of terrain, flat-min, flat-percentile, got "flat""#
        );
        assert_eq!(
            refused(json!([1])),
            "job parameters: must be an object, got [1]"
        );
        assert_eq!(
            refused(json!({"recon": 3})),
            "job parameters: recon must be an object, got 3"
        );
        let e = refused(json!({"recon": {"knn": 10, "plane_epsilon": 0.1}}));
        assert!(
            e.starts_with(
                r#"job parameters: unknown key "recon.plane_epsilon" (allowed: anchor_m, "#
            ),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn ranges_are_checked_where_they_are_obvious() {
        assert_eq!(
            refused(json!({"recon": {"knn": 0}})),
            "job parameters: recon.knn must be a whole number from 1 to 2147483647, got 0"
        );
        assert_eq!(
            refused(json!({"recon": {"knn": 2.5}})),
            "job parameters: recon.knn must be a whole number from 1 to 2147483647, got 2.5"
        );
        assert_eq!(
            refused(json!({"recon": {"plane_epsilon_m": 0}})),
            "job parameters: recon.plane_epsilon_m must be a number > 0, got 0"
        );
        assert_eq!(
            refused(json!({"recon": {"smoothness": -0.1}})),
            "job parameters: recon.smoothness must be a number >= 0, got -0.1"
        );
        assert_eq!(
            refused(json!({"recon": {"flat_roof_quantile": 1.5}})),
            "job parameters: recon.flat_roof_quantile must be a number from 0 to 1, got 1.5"
        );
        JobParams::from_overrides(Some(
            &json!({"recon": {"smoothness": 0, "flat_roof_quantile": 1}}),
        ))
        .unwrap();
    }

    #[test]
    fn overrides_merge_with_the_defaults_and_the_hash_is_of_the_result() {
        let p = JobParams::from_overrides(Some(
            &json!({"base_mode": "flat-min", "recon": {"knn": 12}}),
        ))
        .unwrap();
        assert_eq!(p.base_mode, BaseMode::FlatMin);
        assert_eq!(p.recon.knn, 12);
        assert_eq!(
            p.recon.plane_epsilon_m,
            recon::Params::default().plane_epsilon_m
        );
        let default = JobParams::default();
        assert_eq!(JobParams::from_overrides(None).unwrap(), default);
        let repeated =
            JobParams::from_overrides(Some(&json!({"recon": {"knn": default.recon.knn}}))).unwrap();
        assert_eq!(
            repeated.hash(),
            default.hash(),
            "a default repeated is no change"
        );
        assert_ne!(p.hash(), default.hash());
        assert_eq!(default.hash().len(), 16);
    }

    #[test]
    fn keys_cover_every_field_with_its_type() {
        let keys = keys();
        let find = |p: &str| keys.iter().find(|k| k.path == p).cloned().unwrap();
        assert_eq!(find("recon").kind, KeyType::Object);
        assert_eq!(find("recon.knn").kind, KeyType::Integer);
        assert_eq!(find("recon.plane_epsilon_m").expected(), "a number > 0");
        assert_eq!(find("recon.smoothness").expected(), "a number >= 0");
        assert_eq!(
            find("recon.flat_roof_quantile").expected(),
            "a number from 0 to 1"
        );
        assert_eq!(
            find("base_mode").allowed,
            ["terrain", "flat-min", "flat-percentile"]
        );
        // The range lists name real fields.
        for p in POSITIVE.iter().chain(FRACTIONS) {
            assert!(keys.iter().any(|k| k.path == *p), "{p} is no parameter");
        }
        // Every key accepts its own default.
        let default = serde_json::to_value(JobParams::default()).unwrap();
        check(&default).unwrap();
    }
}
