//! Evaluating a reference (every kind of trajectory, boxed or not) and the
//! pre-run check allocate nothing.

use std::path::Path;

use nalgebra::Vector3;
use spw::Mechanism;
use spw::kinematics::KNEE_OUT;
use spw::trajectory::{
    Circle, JointCsv, JointTrajectory, PaperTrajectory, Quintic, TaskSpace, TrajectoryConfig,
    check_trajectory,
};

use crate::counting_allocator::allocations_during;

fn uneven_times(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.1 * k as f64 + 0.03 * (1.3 * k as f64).sin())
        .collect()
}

fn wavy(t: f64) -> Vector3<f64> {
    Vector3::new(
        0.4 + 0.3 * (1.7 * t).sin(),
        0.5 - 0.2 * (2.3 * t).cos(),
        0.6 + 0.1 * t * t,
    )
}

#[test]
fn evaluation_allocates_nothing() {
    let mech = Mechanism::default();
    let times = uneven_times(50);
    let q: Vec<_> = times.iter().map(|&t| wavy(t)).collect();
    let csv = JointCsv::from_samples(&times, &q, &mech).unwrap();
    let paper = TaskSpace::new(mech.clone(), PaperTrajectory::default(), KNEE_OUT);
    let circle = TaskSpace::new(
        mech.clone(),
        Circle::new(
            Vector3::new(0.005, -0.004, 0.1),
            0.02,
            Vector3::new(1.0, 2.0, 3.0),
            -2.5,
            0.7,
            4.0,
            0.6,
        )
        .unwrap(),
        KNEE_OUT,
    );
    let quintic = TaskSpace::new(
        mech.clone(),
        Quintic::new(
            Vector3::new(0.01, -0.02, 0.09),
            Vector3::new(-0.03, 0.02, 0.12),
            1.5,
            0.5,
        )
        .unwrap(),
        KNEE_OUT,
    );
    let boxed: Box<dyn JointTrajectory> = TrajectoryConfig::default()
        .build(&mech, Path::new("."))
        .unwrap();
    let trajectories: [&dyn JointTrajectory; 5] = [&csv, &paper, &circle, &quintic, &boxed];
    // The counter sees an allocation when there is one.
    assert_eq!(
        allocations_during(|| drop(std::hint::black_box(vec![1u8]))),
        1
    );
    let mut sink = 0.0;
    let n = allocations_during(|| {
        for traj in trajectories {
            for k in 0..200 {
                let t = traj.duration() * k as f64 / 199.0;
                let jp = traj.joint_point(t).unwrap();
                let p = traj.task_position(t).unwrap();
                sink += jp.q.x + jp.qd.y + jp.qdd.z + p.z;
            }
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "allocations during evaluation");
    // The pre-run check allocates nothing either on success.
    let n = allocations_during(|| {
        check_trajectory(&mech, &paper, 0.01, 100.0).unwrap();
    });
    assert_eq!(n, 0, "allocations during check_trajectory");
}
