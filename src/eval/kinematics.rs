//! The kinematic ops of `spw eval`: `ik`, `fk`, `jacobian`.

use crate::kinematics::{KinematicsData, KneeMode, forward_kinematics, inverse_kinematics};
use serde_json::{Value, json};

use super::request::{Request, mat3_json, vec3_json};

pub fn ik(req: &mut Request) -> Result<Value, String> {
    let mech = req.mechanism()?;
    let p = req.vec3("p")?;
    let mode = match req.string("mode")?.as_deref() {
        None | Some("out") => KneeMode::Out,
        Some("in") => KneeMode::In,
        Some(other) => {
            return Err(format!(
                "\"mode\" must be \"out\" or \"in\", got \"{}\"",
                super::json::excerpt(other)
            ));
        }
    };
    let q = inverse_kinematics(&mech, &p, [mode; 3]).map_err(|e| e.to_string())?;
    Ok(json!({ "q": vec3_json(&q) }))
}

pub fn fk(req: &mut Request) -> Result<Value, String> {
    let mech = req.mechanism()?;
    let q = req.vec3("q")?;
    let pose = forward_kinematics(&mech, &q).map_err(|e| e.to_string())?;
    Ok(json!({ "p": vec3_json(&pose.position), "R": mat3_json(&pose.rotation) }))
}

pub fn jacobian(req: &mut Request) -> Result<Value, String> {
    let mech = req.mechanism()?;
    let q = req.vec3("q")?;
    let k = KinematicsData::compute(&mech, &q, &nalgebra::Vector3::zeros())
        .map_err(|e| e.to_string())?;
    Ok(json!({ "J": mat3_json(&k.jacobian) }))
}
