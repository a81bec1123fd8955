//! The fuzzy self-tuning controller in `report.html`: MATLAB's Rule Viewer
//! at the scrubbed time (each rule's firing strength for each joint, the
//! aggregated output sets, the crisp outputs) and the control surfaces in
//! 3D, as data for the page's script.
//!
//! Everything is computed here by the library's engine at the inputs the
//! controller saw at each shown logged sample: per joint `i`,
//! `E_i = k_e,i (q_ref,i - q_meas,i)` and `EC_i = k_ec,i (dq_ref,i - dq_meas,i)`,
//! clamped to the inputs' universes, exactly as
//! [`FuzzyComputedTorque`](crate::control::FuzzyComputedTorque) forms them
//! (so that the crisp outputs reproduce the logged gains
//! `K_P = K_P0 + g_p dKp`, `K_D = K_D0 + g_d dKd`; a test checks it).
//! The page only looks the numbers up.

use serde_json::{Value, json};

use super::html::{b64_f32, b64_f64, decimate};
use crate::control::{ControllerConfig, FuzzyGains};
use crate::error::{Context, Result, ensure};
use crate::fuzzy::{
    CompiledSystem, FisKind, FuzzySystem, MembershipFunction, Resolution, membership_curves,
};
use crate::scenario::Scenario;
use crate::sim::LogRow;

/// Most Rule Viewer samples embedded over all runs of a page (the viewer
/// shows the one nearest the scrubbed time): about 3 KB each for the
/// default system, so 1.6 MB at most.
pub const MAX_RULE_FRAMES: usize = 500;
/// Grid points per input of a drawn control surface.
/// (MATLAB's `gensurf` takes 15.)
pub const SURFACE_GRID: usize = 31;
/// Points of each drawn input membership function.
const CURVE_POINTS: usize = 201;
/// Points of the aggregated set of an exact (continuous) system.
const EXACT_SET_POINTS: usize = 201;

/// The tuning system and scalings of a fuzzy self-tuning run.
pub struct FuzzyTuning {
    pub system: CompiledSystem,
    pub gains: FuzzyGains,
}

impl FuzzyTuning {
    /// The tuning of `scenario`'s controller, `None` when it is not the fuzzy
    /// self-tuning computed torque.
    pub fn of(scenario: &Scenario) -> Result<Option<FuzzyTuning>> {
        let ControllerConfig::FuzzyComputedTorque(c) = &scenario.controller else {
            return Ok(None);
        };
        let system = c
            .compile_system(&scenario.base_dir)
            .context("the fuzzy tuning system of the report's rule viewer")?;
        Ok(Some(FuzzyTuning {
            system,
            gains: c.gains(),
        }))
    }

    /// The fuzzy system's inputs `(E, EC)` of joint `joint` at a logged row:
    /// what [`FuzzyComputedTorque`](crate::control::FuzzyComputedTorque)
    /// evaluated at that step (measured angles and rates, clamped to the
    /// universes).
    pub fn inputs(&self, row: &LogRow, joint: usize) -> [f64; 2] {
        let def = self.system.system();
        let (e_range, ec_range) = (def.inputs[0].range, def.inputs[1].range);
        let g = &self.gains;
        let e = row.q_ref[joint] - row.q_measured[joint];
        let de = row.qd_ref[joint] - row.qd_measured[joint];
        [
            (g.k_e[joint] * e).clamp(e_range[0], e_range[1]),
            (g.k_ec[joint] * de).clamp(ec_range[0], ec_range[1]),
        ]
    }
}

/// Where each output's aggregated set is given: the defuzzification's
/// sample points (MATLAB's 101 by default), 201 for an exact system.
fn set_points(sys: &CompiledSystem) -> usize {
    match sys.resolution() {
        Resolution::Sampled(n) => n,
        Resolution::Exact => EXACT_SET_POINTS,
    }
}

/// Evenly spaced points across `range`, both ends included.
fn grid(range: [f64; 2], n: usize) -> Vec<f64> {
    let mut x = vec![0.0; n];
    crate::fuzzy::linspace_into(range[0], range[1], &mut x);
    x
}

/// Each output's aggregated set on `xs[o]` for the firing strengths
/// `firing`, as [`crate::fuzzy::rule_view`] forms it (the implied set of
/// every rule folded in rule order by the aggregation), on term tables
/// `tables[o][k]` (term `k` of output `o` on `xs[o]`). Rules that do not
/// fire are skipped: their implied set is zero for min and product
/// implication, and zero leaves max, sum and probor aggregation unchanged.
fn aggregate(def: &FuzzySystem, tables: &[Vec<Vec<f64>>], firing: &[f64], out: &mut [Vec<f64>]) {
    for set in out.iter_mut() {
        set.iter_mut().for_each(|a| *a = 0.0);
    }
    for (rule, &w) in def.rules.iter().zip(firing) {
        if w == 0.0 {
            continue;
        }
        for (o, set) in out.iter_mut().enumerate() {
            let k = rule.consequent[o];
            if k == 0 {
                continue;
            }
            let table = &tables[o][k.unsigned_abs() as usize - 1];
            for (a, &m) in set.iter_mut().zip(table) {
                let m = if k < 0 { 1.0 - m } else { m };
                *a = def.agg_method.apply(*a, def.imp_method.apply(w, m));
            }
        }
    }
}

/// Little-endian `u16` values in base64 (a `Uint16Array`).
fn u16_base64(values: &[u16]) -> String {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    super::html::base64(&bytes)
}

/// Each rule's crisp output `z` for each output of a Sugeno system at
/// inputs `x` (a constant, or `p . x + p_0` for a linear consequent), as
/// [`crate::fuzzy::rule_view`] gives them; NaN for a don't-care consequent.
/// Appended output by output, rules in order.
fn sugeno_outputs(def: &FuzzySystem, x: &[f64], out: &mut Vec<f64>) {
    for (o, v) in def.outputs.iter().enumerate() {
        for rule in &def.rules {
            let k = rule.consequent[o];
            let z = if k == 0 {
                f64::NAN
            } else {
                match &v.terms[k.unsigned_abs() as usize - 1].mf {
                    MembershipFunction::Constant(c) => *c,
                    MembershipFunction::Linear(p) => {
                        x.iter().zip(p).map(|(x, c)| x * c).sum::<f64>() + p[x.len()]
                    }
                    MembershipFunction::Shape(_) => f64::NAN,
                }
            };
            out.push(z);
        }
    }
}

/// The page's data of the rule viewer and control surfaces of a run: the
/// system (rule texts, input terms, surfaces) and, at `max_frames` evenly
/// spread logged samples, per joint the inputs, every rule's firing
/// strength, the crisp outputs, the logged gains, and the aggregated sets
/// (Mamdani) or every rule's crisp output `z` (Sugeno: drawn as spikes of
/// its firing strength, whose weighted average or sum is the output).
pub fn fuzzy_json(tuning: &FuzzyTuning, rows: &[LogRow], max_frames: usize) -> Result<Value> {
    let sys = &tuning.system;
    let def = sys.system();
    ensure!(
        def.inputs.len() == 2 && def.outputs.len() == 2,
        "the rule viewer needs the self-tuning shape: 2 inputs, 2 outputs"
    );
    let mamdani = def.kind == FisKind::Mamdani;
    let n = set_points(sys);
    let xs: Vec<Vec<f64>> = def.outputs.iter().map(|v| grid(v.range, n)).collect();
    // Term tables of each output on its points (Mamdani shapes only).
    let tables: Vec<Vec<Vec<f64>>> = def
        .outputs
        .iter()
        .zip(&xs)
        .map(|(v, x)| {
            v.terms
                .iter()
                .map(|t| match t.mf.shape() {
                    Some(s) => x.iter().map(|&y| s.eval(y)).collect(),
                    None => vec![0.0; x.len()],
                })
                .collect()
        })
        .collect();
    let n_rules = def.rules.len();
    let mut ws = sys.workspace();
    let mut outputs = [0.0; 2];
    let mut sets: Vec<Vec<f64>> = xs.iter().map(|x| vec![0.0; x.len()]).collect();
    let (mut t_text, mut inputs, mut firing, mut crisp, mut gains) = (
        String::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let (mut fired_count, mut fired_rule): (Vec<u16>, Vec<u16>) = (Vec::new(), Vec::new());
    let mut set_bytes: Vec<u8> = Vec::new();
    let mut set_spans: Vec<u16> = Vec::new();
    let mut rule_z: Vec<f64> = Vec::new();
    let mut count = 0;
    for i in decimate(rows.len(), max_frames) {
        let row = &rows[i];
        let per_joint: Vec<[f64; 2]> = (0..3).map(|j| tuning.inputs(row, j)).collect();
        // A stopped run's last sample may hold non-finite values: not shown.
        if per_joint.iter().flatten().any(|v| !v.is_finite()) {
            continue;
        }
        if count > 0 {
            t_text.push(';');
        }
        t_text.push_str(&row.t.to_string());
        count += 1;
        for (j, x) in per_joint.iter().enumerate() {
            sys.evaluate(x, &mut outputs, &mut ws)
                .with_context(|| format!("the rule viewer at t = {} s, joint {}", row.t, j + 1))?;
            let w = ws.firing();
            inputs.extend_from_slice(x);
            // Sparse: few of the rules fire at once (at most 4 of the
            // default 49), so only the firing ones travel, as (rule, strength).
            let fired = w.iter().enumerate().filter(|(_, v)| **v != 0.0);
            fired_count.push(fired.clone().count() as u16);
            for (k, &v) in fired {
                fired_rule.push(k as u16);
                firing.push(v);
            }
            crisp.extend_from_slice(&outputs);
            let g = row.gains.map_or([f64::NAN; 2], |g| [g.kp[j], g.kd[j]]);
            gains.extend_from_slice(&g);
            if mamdani {
                aggregate(def, &tables, w, &mut sets);
                for set in &sets {
                    // Membership degrees in [0, 1] to 1/65535: far below a pixel.
                    let q: Vec<u16> = set
                        .iter()
                        .map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16)
                        .collect();
                    // Only the span between the first and last non-zero point.
                    let first = q.iter().position(|&v| v != 0).unwrap_or(q.len());
                    let last = q.iter().rposition(|&v| v != 0).map_or(first, |l| l + 1);
                    set_spans.extend_from_slice(&[first as u16, (last - first) as u16]);
                    for v in &q[first..last] {
                        set_bytes.extend_from_slice(&v.to_le_bytes());
                    }
                }
            } else {
                sugeno_outputs(def, x, &mut rule_z);
            }
        }
    }
    ensure!(count > 0, "no logged sample with finite fuzzy inputs");
    let input_vars: Vec<Value> = def
        .inputs
        .iter()
        .map(|v| {
            let terms: Vec<Value> = membership_curves(v, CURVE_POINTS)
                .into_iter()
                .map(|(name, _, y)| json!({ "name": name, "y": b64_f32(y) }))
                .collect();
            json!({
                "name": v.name, "range": v.range,
                "x": b64_f32(grid(v.range, CURVE_POINTS)), "terms": terms,
            })
        })
        .collect();
    // Both surfaces in one pass over the grid (what `control_surface` gives
    // for each output; a unit test checks it).
    let (sx, sy) = (
        grid(def.inputs[0].range, SURFACE_GRID),
        grid(def.inputs[1].range, SURFACE_GRID),
    );
    let mut z: Vec<Vec<f64>> = (0..2)
        .map(|_| Vec::with_capacity(sx.len() * sy.len()))
        .collect();
    for &y in &sy {
        for &x in &sx {
            sys.evaluate(&[x, y], &mut outputs, &mut ws)?;
            z[0].push(outputs[0]);
            z[1].push(outputs[1]);
        }
    }
    let mut surfaces = Vec::new();
    let mut output_vars = Vec::new();
    for (o, v) in def.outputs.iter().enumerate() {
        surfaces.push(json!({ "x": sx, "y": sy, "z": b64_f32(z[o].iter().copied()) }));
        output_vars.push(json!({ "name": v.name, "range": v.range, "x": b64_f32(xs[o].clone()) }));
    }
    Ok(json!({
        "system": def.name,
        "kind": def.kind.matlab_name(),
        "defuzzification": def.defuzz_method.matlab_name(),
        "resolution": match sys.resolution() {
            Resolution::Exact => "exact".to_string(),
            Resolution::Sampled(n) => format!("sampled {n}"),
        },
        "rules": def.rules.iter().map(|r| def.rule_text(r)).collect::<Vec<_>>(),
        "n_rules": n_rules,
        "inputs": input_vars,
        "outputs": output_vars,
        "surfaces": surfaces,
        "gains": {
            "kp0": tuning.gains.kp0.as_slice(), "g_p": tuning.gains.g_p.as_slice(),
            "kd0": tuning.gains.kd0.as_slice(), "g_d": tuning.gains.g_d.as_slice(),
        },
        "frames": count,
        "t_text": t_text,
        "frame_inputs": b64_f64(inputs),
        // Per frame and joint: how many rules fire; then each one's index
        // and strength, in rule order.
        "frame_fired": u16_base64(&fired_count),
        "frame_fired_rules": u16_base64(&fired_rule),
        "frame_firing": b64_f64(firing),
        "frame_outputs": b64_f64(crisp),
        "frame_gains": b64_f64(gains),
        // Per frame, joint and output: the first point and the length of
        // the set's non-zero span, then those points (16-bit fractions of 1).
        "frame_set_spans": u16_base64(&set_spans),
        "frame_sets": super::html::base64(&set_bytes),
        // Sugeno: per frame, joint, output and rule, the rule's output z
        // (f32: for drawing; NaN for a don't care).
        "frame_rule_outputs": b64_f32(rule_z),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::{AggMethod, ImpMethod, control_surface, default_self_tuning, rule_view};

    /// The page's surfaces are the library's `control_surface`, exactly.
    #[test]
    fn surfaces_equal_control_surface() {
        let sys = CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap();
        let tuning = FuzzyTuning {
            system: sys,
            gains: FuzzyGains::default(),
        };
        let row = LogRow {
            t: 0.0,
            q_ref: nalgebra::Vector3::new(0.01, 0.0, -0.002),
            q: nalgebra::Vector3::zeros(),
            qd_ref: nalgebra::Vector3::zeros(),
            qd: nalgebra::Vector3::zeros(),
            tau: nalgebra::Vector3::zeros(),
            gains: None,
            estimate: None,
            p_ref: nalgebra::Vector3::zeros(),
            p: nalgebra::Vector3::zeros(),
            task_error: 0.0,
            q_measured: nalgebra::Vector3::zeros(),
            qd_measured: nalgebra::Vector3::new(0.1, 0.0, 0.0),
            saturated: false,
        };
        let v = fuzzy_json(&tuning, std::slice::from_ref(&row), 10).unwrap();
        for o in 0..2 {
            let (x, y, z) = control_surface(&tuning.system, o, SURFACE_GRID).unwrap();
            let s = &v["surfaces"][o];
            assert_eq!(s["x"], serde_json::json!(x));
            assert_eq!(s["y"], serde_json::json!(y));
            assert_eq!(s["z"], serde_json::json!(b64_f32(z)));
        }
        // The one frame: joint 1's inputs E = 150 * 0.01 = 1.5, EC = 15 * -0.1 = -1.5.
        assert_eq!(tuning.inputs(&row, 0), [1.5, -1.5]);
        assert_eq!(v["frames"], 1);
    }

    /// A Sugeno system's page data: every rule's output `z` at each frame is
    /// the library's Rule Viewer's (`sugeno_output`), and the firing-weighted
    /// average of those spikes is the crisp output the page shows.
    #[test]
    fn sugeno_rule_outputs_equal_the_rule_viewers() {
        use crate::fuzzy::{DefuzzMethod, Term};
        let mut def = default_self_tuning();
        def.kind = FisKind::Sugeno;
        def.defuzz_method = DefuzzMethod::Wtaver;
        // Constant consequents for dKp, linear ones for dKd.
        for v in &mut def.outputs {
            let n = v.terms.len();
            v.terms = (0..n)
                .map(|k| {
                    let c = v.range[0] + (v.range[1] - v.range[0]) * k as f64 / (n - 1) as f64;
                    let mf = if v.name.ends_with("p") {
                        MembershipFunction::Constant(c)
                    } else {
                        MembershipFunction::Linear(vec![0.01 * k as f64, -0.02, c])
                    };
                    Term {
                        name: v.terms[k].name.clone(),
                        mf,
                    }
                })
                .collect();
        }
        let sys = CompiledSystem::new(&def, Resolution::default()).unwrap();
        let tuning = FuzzyTuning {
            system: sys,
            gains: FuzzyGains::default(),
        };
        let rows: Vec<LogRow> = (0..7)
            .map(|k| {
                let e = 0.004 * (k as f64 - 3.0);
                LogRow {
                    t: 0.01 * k as f64,
                    q_ref: nalgebra::Vector3::new(e, -0.5 * e, 0.002),
                    q: nalgebra::Vector3::zeros(),
                    qd_ref: nalgebra::Vector3::new(0.0, 0.03 * k as f64, -0.1),
                    qd: nalgebra::Vector3::zeros(),
                    tau: nalgebra::Vector3::zeros(),
                    gains: None,
                    estimate: None,
                    p_ref: nalgebra::Vector3::zeros(),
                    p: nalgebra::Vector3::zeros(),
                    task_error: 0.0,
                    q_measured: nalgebra::Vector3::zeros(),
                    qd_measured: nalgebra::Vector3::zeros(),
                    saturated: false,
                }
            })
            .collect();
        let v = fuzzy_json(&tuning, &rows, 10).unwrap();
        assert_eq!(v["kind"], "sugeno");
        assert_eq!(v["frame_sets"], "", "no sampled sets for Sugeno");
        assert_eq!(v["frame_set_spans"], "");
        let decode = |key: &str| -> Vec<u8> { base64_decode(v[key].as_str().unwrap()) };
        let z: Vec<f32> = decode("frame_rule_outputs")
            .chunks(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let crisp: Vec<f64> = decode("frame_outputs")
            .chunks(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        let r = def.rules.len();
        assert_eq!(z.len(), rows.len() * 3 * 2 * r);
        // The sparse firing strengths, made dense again.
        let u16s = |key: &str| -> Vec<u16> {
            decode(key)
                .chunks(2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]))
                .collect()
        };
        let (count, rule) = (u16s("frame_fired"), u16s("frame_fired_rules"));
        let w: Vec<f64> = decode("frame_firing")
            .chunks(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(count.len(), rows.len() * 3);
        assert_eq!(
            (rule.len(), w.len()),
            (count.iter().map(|&c| c as usize).sum(), rule.len())
        );
        let mut dense = vec![0.0; rows.len() * 3 * r];
        let mut n = 0;
        for (fj, &c) in count.iter().enumerate() {
            for _ in 0..c {
                dense[fj * r + rule[n] as usize] = w[n];
                n += 1;
            }
        }
        let mut spread = 0.0f64;
        for (f, row) in rows.iter().enumerate() {
            for j in 0..3 {
                let x = tuning.inputs(row, j);
                let view = rule_view(&tuning.system, &x, 0).unwrap();
                let firing: Vec<f64> = view.rules.iter().map(|r| r.firing).collect();
                assert_eq!(dense[(f * 3 + j) * r..(f * 3 + j + 1) * r], firing[..]);
                assert!(
                    firing.iter().filter(|&&w| w == 0.0).count() > r / 2,
                    "sparse"
                );
                for o in 0..2 {
                    let at = |k: usize| z[((f * 3 + j) * 2 + o) * r + k];
                    let (mut num, mut den) = (0.0, 0.0);
                    for (k, rule) in view.rules.iter().enumerate() {
                        let want = rule.sugeno_output[o].unwrap() as f32;
                        assert_eq!(at(k), want, "frame {f} joint {j} output {o} rule {k}");
                        num += rule.firing * f64::from(at(k));
                        den += rule.firing;
                    }
                    let shown = crisp[(f * 3 + j) * 2 + o];
                    assert_eq!(shown, view.outputs[o].value);
                    // The weighted average of the drawn (f32) spikes: within
                    // f32 rounding of the output range.
                    assert!((num / den - shown).abs() < 1e-6, "{} vs {shown}", num / den);
                    spread = spread.max(shown.abs());
                }
            }
        }
        assert!(spread > 0.05, "the inputs should move the outputs off zero");
    }

    fn base64_decode(s: &str) -> Vec<u8> {
        const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = Vec::new();
        let mut acc = 0u32;
        let mut bits = 0;
        for c in s.bytes().filter(|&c| c != b'=') {
            acc = (acc << 6) | ABC.iter().position(|&a| a == c).unwrap() as u32;
            bits += 6;
            if bits >= 8 {
                bits -= 8;
                out.push((acc >> bits) as u8);
                acc &= (1 << bits) - 1;
            }
        }
        out
    }

    /// The page's aggregated sets are the library's Rule Viewer's, exactly,
    /// for every implication and aggregation the engine has.
    #[test]
    fn aggregate_equals_the_rule_viewers() {
        for imp in [ImpMethod::Min, ImpMethod::Prod] {
            for agg in [AggMethod::Max, AggMethod::Sum, AggMethod::Probor] {
                let mut def = default_self_tuning();
                def.imp_method = imp;
                def.agg_method = agg;
                let sys = CompiledSystem::new(&def, Resolution::default()).unwrap();
                let n = set_points(&sys);
                let xs: Vec<Vec<f64>> = def.outputs.iter().map(|v| grid(v.range, n)).collect();
                let tables: Vec<Vec<Vec<f64>>> = def
                    .outputs
                    .iter()
                    .zip(&xs)
                    .map(|(v, x)| {
                        v.terms
                            .iter()
                            .map(|t| x.iter().map(|&y| t.mf.shape().unwrap().eval(y)).collect())
                            .collect()
                    })
                    .collect();
                for x in [
                    [0.0, 0.0],
                    [-0.5, 1.7],
                    [2.9, -3.0],
                    [-1.25, -0.4],
                    [3.0, 3.0],
                ] {
                    let view = rule_view(&sys, &x, 0).unwrap();
                    let w = sys.firing_strengths(&x).unwrap();
                    let mut ws = sys.workspace();
                    let mut out = [0.0; 2];
                    sys.evaluate(&x, &mut out, &mut ws).unwrap();
                    assert_eq!(ws.firing(), &w[..]);
                    let mut sets: Vec<Vec<f64>> = xs.iter().map(|x| vec![0.0; x.len()]).collect();
                    aggregate(&def, &tables, &w, &mut sets);
                    for (o, set) in sets.iter().enumerate() {
                        assert_eq!(view.outputs[o].x, xs[o]);
                        assert_eq!(*set, view.outputs[o].aggregate, "{imp:?} {agg:?} at {x:?}");
                    }
                }
            }
        }
    }
}
