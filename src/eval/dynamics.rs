//! The dynamic ops of `spw eval`: `dynamics`, `forward_dynamics`, `energy`.

use crate::dynamics::{Dynamics, FullModel, LumpedModel, ModelKind};
use serde_json::{Value, json};

use super::request::{Request, mat3_json, vec3_json};

/// The model named by `"model"` (default `"full"`), on the request's mechanism.
fn model(req: &mut Request) -> Result<Box<dyn Dynamics>, String> {
    let kind = req.model_kind()?;
    let config = req.mechanism_config()?;
    let mech = config.build().map_err(|e| format!("\"mechanism\": {e}"))?;
    match kind {
        ModelKind::Full => Ok(Box::new(FullModel::new(mech))),
        ModelKind::Lumped => {
            if config.has_payload_keys() {
                return Err("\"mechanism\": payload_mass, payload_offset and payload_inertia are keys \
                            of the full model only; the lumped model (the paper's estimate) has no payload"
                    .into());
            }
            Ok(Box::new(LumpedModel::new(mech).map_err(|e| e.to_string())?))
        }
    }
}

pub fn dynamics(req: &mut Request) -> Result<Value, String> {
    let m = model(req)?;
    let q = req.vec3("q")?;
    let qd = req.vec3("qd")?;
    let (_, t) = m.evaluate(&q, &qd).map_err(|e| e.to_string())?;
    Ok(
        json!({ "M": mat3_json(&t.mass_matrix), "c": vec3_json(&t.velocity_product), "g": vec3_json(&t.gravity) }),
    )
}

pub fn forward_dynamics(req: &mut Request) -> Result<Value, String> {
    let m = model(req)?;
    let q = req.vec3("q")?;
    let qd = req.vec3("qd")?;
    let tau = req.vec3("tau")?;
    let qdd = m
        .forward_dynamics(&q, &qd, &tau)
        .map_err(|e| e.to_string())?;
    Ok(json!({ "qdd": vec3_json(&qdd) }))
}

pub fn energy(req: &mut Request) -> Result<Value, String> {
    let m = model(req)?;
    let q = req.vec3("q")?;
    let qd = req.vec3("qd")?;
    let e = m.energy(&q, &qd).map_err(|e| e.to_string())?;
    Ok(json!({ "kinetic": e.kinetic, "potential": e.potential }))
}
