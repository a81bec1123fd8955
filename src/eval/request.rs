//! One request of `spw eval`: its keys taken one by one, so that any key left
//! at the end is unknown, and the warnings its reply will carry.

use nalgebra::{Matrix3, Vector3};
use serde_json::{Map, Value, json};

use super::json::{excerpt, excerpt_value, shorten_map};
use crate::dynamics::ModelKind;
use crate::{Mechanism, MechanismConfig};

/// A request whose keys are taken one by one; any key left at the end is unknown.
pub struct Request {
    map: Map<String, Value>,
    warnings: Vec<String>,
}

impl Request {
    pub fn new(map: Map<String, Value>) -> Self {
        Request {
            map,
            warnings: Vec::new(),
        }
    }

    /// Adds a warning to the reply (a result that stands but deserves a note).
    pub fn warn(&mut self, message: String) {
        self.warnings.push(message);
    }

    /// Takes the warnings gathered so far.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// An optional key of any value.
    pub fn any(&mut self, key: &str) -> Option<Value> {
        self.map.remove(key)
    }

    /// An optional string.
    pub fn string(&mut self, key: &str) -> Result<Option<String>, String> {
        match self.map.remove(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => Err(format!(
                "\"{key}\" must be a string, got {}",
                excerpt_value(&other)
            )),
        }
    }

    /// An optional non-negative integer.
    pub fn count(&mut self, key: &str) -> Result<Option<u64>, String> {
        match self.map.remove(key) {
            None => Ok(None),
            Some(Value::Number(n)) if n.as_u64().is_some() => Ok(n.as_u64()),
            Some(other) => Err(format!(
                "\"{key}\" must be a non-negative integer, got {}",
                excerpt_value(&other)
            )),
        }
    }

    /// A required array of finite numbers of any length.
    pub fn numbers(&mut self, key: &str) -> Result<Vec<f64>, String> {
        let v = self
            .map
            .remove(key)
            .ok_or_else(|| format!("missing \"{key}\""))?;
        numbers_of(key, &v)
    }

    /// A required vector of 3 finite numbers.
    pub fn vec3(&mut self, key: &str) -> Result<Vector3<f64>, String> {
        let v = self.numbers(key)?;
        if v.len() != 3 {
            return Err(format!("\"{key}\" must hold 3 numbers, got {}", v.len()));
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    /// The `"mechanism"` object (defaults where absent), as a configuration.
    pub fn mechanism_config(&mut self) -> Result<MechanismConfig, String> {
        match self.map.remove("mechanism") {
            None => Ok(MechanismConfig::default()),
            Some(Value::Object(map)) => mechanism_of(map),
            Some(other) => Err(format!(
                "\"mechanism\" must be an object, got {}",
                excerpt_value(&other)
            )),
        }
    }

    /// The `"model"` key: `"full"` (default) or `"lumped"`.
    pub fn model_kind(&mut self) -> Result<ModelKind, String> {
        match self.string("model")?.as_deref() {
            None | Some("full") => Ok(ModelKind::Full),
            Some("lumped") => Ok(ModelKind::Lumped),
            Some(other) => Err(format!(
                "\"model\" must be \"full\" or \"lumped\", got \"{}\"",
                excerpt(other)
            )),
        }
    }

    /// The validated mechanism of the request.
    pub fn mechanism(&mut self) -> Result<Mechanism, String> {
        self.mechanism_config()?
            .build()
            .map_err(|e| format!("\"mechanism\": {e}"))
    }

    /// Fails on any key not taken.
    pub fn finish(&self) -> Result<(), String> {
        if let Some(key) = self.map.keys().next() {
            return Err(format!("unknown key \"{}\" for this op", excerpt(key)));
        }
        Ok(())
    }
}

/// The mechanism configuration of a `"mechanism"` object; an error names the
/// key at fault (serde's own message does not say which key held a bad value).
fn mechanism_of(map: Map<String, Value>) -> Result<MechanismConfig, String> {
    let map = shorten_map(map);
    serde_json::from_value(Value::Object(map.clone())).map_err(|e| {
        let culprit = map.iter().find(|(k, v)| {
            let one = Map::from_iter([((*k).clone(), (*v).clone())]);
            serde_json::from_value::<MechanismConfig>(Value::Object(one)).is_err()
        });
        match culprit {
            Some((key, _)) if !e.to_string().contains("unknown field") => {
                format!("\"mechanism\": {key}: {e}")
            }
            _ => format!("\"mechanism\": {e}"),
        }
    })
}

fn numbers_of(key: &str, v: &Value) -> Result<Vec<f64>, String> {
    let Value::Array(items) = v else {
        return Err(format!(
            "\"{key}\" must be an array of numbers, got {}",
            excerpt_value(v)
        ));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, x)| match x.as_f64() {
            Some(f) if f.is_finite() => Ok(f),
            _ => Err(format!(
                "\"{key}\"[{i}] must be a finite number, got {}",
                excerpt_value(x)
            )),
        })
        .collect()
}

/// A vector as a JSON array.
pub fn vec3_json(v: &Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

/// A matrix as a JSON array of 3 rows.
pub fn mat3_json(m: &Matrix3<f64>) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}
