//! Scenario parameters addressed by dotted path (`plant.platform_mass`,
//! `controller.kp`, `sim.sensors.angle_noise`): which paths a scenario has,
//! and the value each has in it.
//!
//! A path is known when the scenario's resolved table (every default written
//! out) holds it, with two additions the resolved table leaves implicit: a
//! `[plant]` or `[estimate]` key that overrides a `[mechanism]` key takes the
//! `[mechanism]` value when it is not set (the real machine and the estimate
//! are the designed mechanism unless told otherwise), and the plant's payload
//! keys default to no payload (mass 0, offset 0, inertia 0).

use crate::error::{Result, bail};
use toml::{Table, Value};

use crate::scenario::get_path;

/// The payload keys of `[plant]` and their value when no payload is set.
fn payload_default(key: &str) -> Option<Value> {
    let zeros = || Value::Array(vec![Value::Float(0.0); 3]);
    match key {
        "payload_mass" => Some(Value::Float(0.0)),
        "payload_offset" => Some(zeros()),
        "payload_inertia" => Some(Value::Array(vec![zeros(), zeros(), zeros()])),
        _ => None,
    }
}

/// The value at `path` in a resolved scenario table, with the implicit
/// `[plant]`/`[estimate]` values described in the module documentation.
pub fn base_value(resolved: &Table, path: &str) -> Option<Value> {
    if let Some(v) = get_path(resolved, path) {
        return Some(v.clone());
    }
    let (section, key) = path.split_once('.')?;
    if key.contains('.') || !(section == "plant" || section == "estimate") {
        return None;
    }
    if let Some(v) = get_path(resolved, &format!("mechanism.{key}")) {
        return Some(v.clone());
    }
    if section == "plant" {
        return payload_default(key);
    }
    None
}

/// Checks that `path` names a parameter of the scenario, with an error that
/// names the path, the study entry it came from (`what`) and the keys that
/// do exist where it went wrong.
pub fn check_path(resolved: &Table, path: &str, what: &str) -> Result<Value> {
    if path.is_empty() || path.split('.').any(str::is_empty) {
        bail!("{what}: `{path}` is not a dotted parameter path such as `plant.platform_mass`");
    }
    if let Some(v) = base_value(resolved, path) {
        return Ok(v);
    }
    // The deepest table on the way, to say what it does hold.
    let parts: Vec<&str> = path.split('.').collect();
    let mut table = resolved;
    let mut depth = 0;
    for part in &parts[..parts.len() - 1] {
        match table.get(*part).and_then(Value::as_table) {
            Some(t) => {
                table = t;
                depth += 1;
            }
            None => break,
        }
    }
    let mut keys: Vec<String> = table.keys().cloned().collect();
    if depth == 1 && (parts[0] == "plant" || parts[0] == "estimate") {
        if let Some(m) = resolved.get("mechanism").and_then(Value::as_table) {
            keys.extend(m.keys().cloned());
        }
        if parts[0] == "plant" {
            keys.extend(["payload_mass", "payload_offset", "payload_inertia"].map(String::from));
        }
    }
    keys.sort();
    keys.dedup();
    let place = if depth == 0 {
        "the scenario".to_string()
    } else {
        format!("[{}]", parts[..depth].join("."))
    };
    bail!(
        "{what}: unknown parameter `{path}`: the scenario has no such key ({place} has {})",
        keys.join(", ")
    )
}

/// The numbers of a parameter value: a number, or an array of numbers.
/// `None` for anything else (strings, tables, integers).
pub fn numbers(value: &Value) -> Option<Vec<f64>> {
    match value {
        Value::Float(x) => Some(vec![*x]),
        Value::Array(items) => items
            .iter()
            .map(|v| match v {
                Value::Float(x) => Some(*x),
                Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect(),
        _ => None,
    }
}

/// Physical units of a parameter, for figure axes, when the key says them.
/// `gain_units` are the controller's units of `K_P` and `K_D`.
pub fn units(path: &str, gain_units: (&str, &str)) -> Option<String> {
    let key = path.rsplit('.').next().unwrap_or(path);
    let u = match key {
        "kp" => gain_units.0,
        "kd" => gain_units.1,
        "control_rate" | "frequency" => "Hz",
        "duration" | "step" | "max_step" | "min_step" => "s",
        "torque_limit" | "coulomb" | "amplitude" | "constant" => "N m",
        "viscous" => "N m s/rad",
        "initial_offset" | "angle_noise" | "phase" => "rad",
        "velocity_noise" | "max_joint_rate" | "smoothing_velocity" => "rad/s",
        "settling_band" | "payload_offset" => "m",
        k if k.ends_with("_mass") => "kg",
        k if k.ends_with("_inertia") => "kg m^2",
        k if k.ends_with("_length") || k.ends_with("_radius") => "m",
        _ => return None,
    };
    (!u.is_empty()).then(|| u.to_string())
}
