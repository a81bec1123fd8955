//! The wrist as a MuJoCo model (MJCF): the full model's ten bodies with its
//! masses and inertias, in a kinematic tree whose three loops are closed by
//! `connect` equality constraints at the spherical joints.
//!
//! The tree (docs/cosimulation.md has the picture):
//!
//! - `rotor_i` on a hinge `alpha_i` at `B_i` (axis `-t_i`, so that the joint
//!   value is spw's `alpha_i`), carrying the rotor inertia `I_m` about the
//!   axis; `master_i` welded to it (a slender rod `B_i -> S_i`);
//! - `platform` on a free joint, the ring (plus the payload, merged into one
//!   rigid body), and under it `driven_i` on the platform revolute joint at
//!   `D_i` (axis `R_D t_i`), a slender rod `D_i -> S_i`;
//! - `connect` `knee_i` joins `master_i` and `driven_i` at `S_i`: MuJoCo's
//!   ball joint outside the tree. 12 degrees of freedom, 9 constraints, 3
//!   left: the actuated joints, each driven by a `motor`.
//!
//! Every body is written in its pose at the scenario's initial state (from
//! spw's exact kinematics), so that the keyframe `initial` is the model's
//! reference configuration and closes the loops exactly. Body frames are
//! parallel to the base frame there; inertias are given in them
//! (`fullinertia`).

use std::fmt::Write;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::export::fmu::Initial;
use crate::kinematics::{forward_kinematics, spherical_joints};
use crate::mechanism::Mechanism;
use crate::scenario::Scenario;

/// An MJCF model and what it was built from.
#[derive(Clone, Debug)]
pub struct Mjcf {
    pub xml: String,
    /// Number of bodies, the world excluded (ten).
    pub bodies: usize,
    /// The joint angles of the keyframe, rad.
    pub keyframe_q: [f64; 3],
}

/// Solver settings written into the model: tight enough that MuJoCo's
/// constrained dynamics agree with the full model to about 1e-8 relative
/// (docs/cosimulation.md explains the soft constraints).
const SOLREF: &str = "0.0001 1";
const SOLIMP: &str = "0.9999 0.9999 0.0001 0.5 2";

fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// Shortest round-trip form, exponent when shorter; `-0` written as `0`.
fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    let fixed = format!("{x}");
    let exp = format!("{x:e}");
    if fixed.len() <= exp.len() { fixed } else { exp }
}

/// `fullinertia` order: M11 M22 M33 M12 M13 M23.
fn full_inertia(m: &Matrix3<f64>) -> String {
    [
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 2)],
    ]
    .map(num)
    .join(" ")
}

/// A rod's axial inertia as a fraction of a uniform rod's transverse one.
/// spw's slender rods have none, MuJoCo needs positive eigenvalues: the
/// spin it adds changes the joint accelerations by about this fraction.
const AXIAL_FRACTION: f64 = 1e-9;

/// The inertia of a slender rod of mass `m` and length `l` along the unit
/// vector `e`, about its centre: `transverse` across, a trace along.
fn rod_inertia(transverse: f64, m: f64, l: f64, e: &Vector3<f64>) -> Matrix3<f64> {
    let axial = AXIAL_FRACTION * transverse.max(m * l * l / 12.0);
    let along = e * e.transpose();
    transverse * (Matrix3::identity() - along) + axial * along
}

impl Mjcf {
    /// The model of the scenario's plant (its mechanism, payload, viscous
    /// friction and actuator limits), posed at the scenario's initial state.
    pub fn from_scenario(scenario: &Scenario) -> Result<Mjcf> {
        let initial = Initial::from_scenario(scenario)?;
        let mech = scenario.plant_mechanism()?;
        let setup_plant = scenario.setup()?.plant;
        let friction = setup_plant.friction;
        let q = Vector3::from(initial.q);
        Self::build(
            &mech,
            &q,
            &scenario.name,
            &friction.viscous,
            &friction.coulomb,
            &scenario.sim.torque_limit,
        )
        .map(|xml| Mjcf {
            xml,
            bodies: 10,
            keyframe_q: initial.q,
        })
        .map_err(|e| Error::Input(format!("the MJCF model at q = {:?} rad: {e}", initial.q)))
    }

    fn build(
        mech: &Mechanism,
        q: &Vector3<f64>,
        name: &str,
        viscous: &[f64; 3],
        coulomb: &[f64; 3],
        torque_limit: &[f64; 3],
    ) -> Result<String> {
        // The full model is built to check the mechanism the same way.
        let full = crate::dynamics::FullModel::new(mech.clone());
        let p = mech.params();
        let l = mech.link_length();
        let r = mech.radius();
        let pose = forward_kinematics(full.mechanism(), q)?;
        let knees = spherical_joints(mech, q);
        let (pc, rd) = (pose.position, pose.rotation);
        let legs = mech.legs();
        let i_master = mech.master_link_inertia();
        let i_driven = mech.driven_link_inertia();

        // The platform body: the ring, plus the payload merged by the
        // parallel-axis theorem about their common centre of mass.
        let ring_principal = Vector3::new(
            p.platform_mass * r * r / 2.0,
            p.platform_mass * r * r / 2.0,
            p.platform_mass * r * r,
        );
        let ring = rd * Matrix3::from_diagonal(&ring_principal) * rd.transpose();
        let (mut mass, mut com, mut inertia) = (p.platform_mass, Vector3::zeros(), ring);
        let mut merged = false;
        if let Some(load) = mech.payload()
            && load.mass + load.inertia.abs().max() > 0.0
        {
            let c_load = rd * load.offset;
            let total = mass + load.mass;
            let c = (c_load * load.mass) / total;
            let shift = |m: f64, d: Vector3<f64>| {
                m * (d.norm_squared() * Matrix3::identity() - d * d.transpose())
            };
            inertia = ring
                + shift(p.platform_mass, -c)
                + rd * load.inertia * rd.transpose()
                + shift(load.mass, c_load - c);
            mass = total;
            com = c;
            merged = true;
        }

        let mut x = String::with_capacity(8192);
        let _ = writeln!(
            x,
            "<!-- spw {}: the 3-RSR spheroid wrist of scenario '{}', the full rigid-body model's bodies.",
            env!("CARGO_PKG_VERSION"),
            name
        );
        let _ = writeln!(
            x,
            "     Written by `spw export mjcf`; docs/cosimulation.md explains the tree, the constraints and the solver settings. -->"
        );
        let _ = writeln!(x, r#"<mujoco model="spw_{name}">"#);
        let _ = writeln!(
            x,
            r#"  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>"#
        );
        let _ = writeln!(
            x,
            r#"  <option gravity="0 0 {}" timestep="0.0001" integrator="RK4" solver="Newton" iterations="200" tolerance="1e-15" ls_tolerance="1e-12"/>"#,
            num(-p.gravity)
        );
        let _ = writeln!(x, r#"  <default>"#);
        let _ = writeln!(x, r#"    <geom contype="0" conaffinity="0" group="1"/>"#);
        let _ = writeln!(x, r#"    <equality solref="{SOLREF}" solimp="{SOLIMP}"/>"#);
        let _ = writeln!(x, r#"  </default>"#);
        let _ = writeln!(
            x,
            r#"  <visual><global azimuth="120" elevation="-20"/></visual>"#
        );
        let _ = writeln!(x, r#"  <worldbody>"#);
        let _ = writeln!(x, r#"    <light pos="0 0 0.5" dir="0 0 -1"/>"#);
        let _ = writeln!(
            x,
            r#"    <geom name="base" type="cylinder" size="{} 0.002" pos="0 0 -0.002" rgba="0.5 0.5 0.55 1"/>"#,
            num(1.4 * r)
        );
        for (i, leg) in legs.iter().enumerate() {
            let k = i + 1;
            let b = leg.base_joint;
            let s = knees[i];
            let e = (s - b) / l;
            let axis = -leg.tangential;
            // The rotor turns about the fixed axis only: its mass (not part of
            // spw's model) sits on the axis and its transverse inertia is
            // never excited, so neither changes the joint-space dynamics.
            let rotor = p.motor_inertia * axis * axis.transpose()
                + 0.5 * p.motor_inertia * (Matrix3::identity() - axis * axis.transpose());
            let _ = writeln!(x, r#"    <body name="rotor{k}" pos="{}">"#, v3(&b));
            let _ = writeln!(
                x,
                r#"      <joint name="alpha{k}" type="hinge" axis="{}" ref="{}" damping="{}" frictionloss="{}"/>"#,
                v3(&axis),
                num(q[i]),
                num(viscous[i]),
                num(coulomb[i])
            );
            let _ = writeln!(
                x,
                r#"      <inertial pos="0 0 0" mass="{}" fullinertia="{}"/>"#,
                num(1e-6),
                full_inertia(&rotor)
            );
            let _ = writeln!(
                x,
                r#"      <geom type="cylinder" size="0.004 0.003" zaxis="{}" rgba="0.2 0.2 0.2 1"/>"#,
                v3(&axis)
            );
            let _ = writeln!(x, r#"      <body name="master{k}">"#);
            let _ = writeln!(
                x,
                r#"        <inertial pos="{}" mass="{}" fullinertia="{}"/>"#,
                v3(&((s - b) / 2.0)),
                num(p.master_mass),
                full_inertia(&rod_inertia(i_master, p.master_mass, l, &e))
            );
            let _ = writeln!(
                x,
                r#"        <geom type="capsule" fromto="0 0 0 {}" size="0.003" rgba="0.8 0.3 0.2 1"/>"#,
                v3(&(s - b))
            );
            let _ = writeln!(
                x,
                r#"        <site name="knee{k}" pos="{}" size="0.002"/>"#,
                v3(&(s - b))
            );
            let _ = writeln!(x, r#"      </body>"#);
            let _ = writeln!(x, r#"    </body>"#);
        }
        let _ = writeln!(x, r#"    <body name="platform" pos="{}">"#, v3(&pc));
        let _ = writeln!(x, r#"      <freejoint name="platform"/>"#);
        let platform_inertial = if merged {
            format!(r#"fullinertia="{}""#, full_inertia(&inertia))
        } else {
            // The ring alone sits on the edge of the triangle inequality
            // (A + B = C): its principal values and axes are written exactly,
            // where a rotated full matrix would miss it by a rounding error.
            let quat = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rd));
            format!(
                r#"quat="{} {} {} {}" diaginertia="{}""#,
                num(quat.w),
                num(quat.i),
                num(quat.j),
                num(quat.k),
                v3(&ring_principal)
            )
        };
        let _ = writeln!(
            x,
            r#"      <inertial pos="{}" mass="{}" {platform_inertial}/>"#,
            v3(&com),
            num(mass),
        );
        let _ = writeln!(
            x,
            r#"      <geom type="cylinder" size="{} 0.002" zaxis="{}" rgba="0.3 0.5 0.8 0.8"/>"#,
            num(r),
            v3(&rd.column(2).into_owned())
        );
        let _ = writeln!(
            x,
            r#"      <site name="platform_centre" pos="0 0 0" size="0.003"/>"#
        );
        for (i, leg) in legs.iter().enumerate() {
            let k = i + 1;
            let d = pc + r * (rd * leg.radial);
            let s = knees[i];
            let e1 = (d - s) / l;
            let _ = writeln!(
                x,
                r#"      <body name="driven{k}" pos="{}">"#,
                v3(&(d - pc))
            );
            let _ = writeln!(
                x,
                r#"        <joint name="platform_joint{k}" type="hinge" axis="{}"/>"#,
                v3(&(rd * leg.tangential))
            );
            let _ = writeln!(
                x,
                r#"        <inertial pos="{}" mass="{}" fullinertia="{}"/>"#,
                v3(&((s - d) / 2.0)),
                num(p.driven_mass),
                full_inertia(&rod_inertia(i_driven, p.driven_mass, l, &e1))
            );
            let _ = writeln!(
                x,
                r#"        <geom type="capsule" fromto="0 0 0 {}" size="0.0025" rgba="0.9 0.7 0.2 1"/>"#,
                v3(&(s - d))
            );
            let _ = writeln!(x, r#"      </body>"#);
        }
        let _ = writeln!(x, r#"    </body>"#);
        let _ = writeln!(x, r#"  </worldbody>"#);
        let _ = writeln!(x, r#"  <equality>"#);
        for (i, leg) in legs.iter().enumerate() {
            let k = i + 1;
            let _ = writeln!(
                x,
                r#"    <connect name="knee{k}" body1="master{k}" body2="driven{k}" anchor="{}"/>"#,
                v3(&(knees[i] - leg.base_joint))
            );
        }
        let _ = writeln!(x, r#"  </equality>"#);
        let _ = writeln!(x, r#"  <actuator>"#);
        for (i, limit) in torque_limit.iter().enumerate() {
            let k = i + 1;
            let range = if limit.is_finite() {
                format!(r#" ctrlrange="{} {}""#, num(-limit), num(*limit))
            } else {
                String::new()
            };
            let _ = writeln!(
                x,
                r#"    <motor name="tau{k}" joint="alpha{k}" gear="1"{range}/>"#
            );
        }
        let _ = writeln!(x, r#"  </actuator>"#);
        let qpos: Vec<String> = q
            .iter()
            .map(|v| num(*v))
            .chain(pc.iter().map(|v| num(*v)))
            .chain(["1", "0", "0", "0", "0", "0", "0"].map(String::from))
            .collect();
        let _ = writeln!(x, r#"  <keyframe>"#);
        let _ = writeln!(x, r#"    <key name="initial" qpos="{}"/>"#, qpos.join(" "));
        let _ = writeln!(x, r#"  </keyframe>"#);
        let _ = writeln!(x, r#"</mujoco>"#);
        Ok(x)
    }
}
