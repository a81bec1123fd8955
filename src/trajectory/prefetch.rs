//! A reference whose values at a run's sampling instants are computed ahead,
//! on another thread, while the run goes on.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector3;

use super::{JointPoint, JointTrajectory};
use crate::error::Result;

/// A reference `R` with a table of its values at the sampling instants
/// `t_k = k * period`, `k = 0, 1, ..., instants - 1`, that
/// [`fill`](Self::fill) computes (in order, on whichever thread calls it)
/// while a run reads them.
///
/// A lookup serves `joint_point(t)` and `task_position(t)` from the table
/// when `t` is bit for bit a sampling instant (`k as f64 * period`, the time
/// [`crate::sim::Simulation`] asks for) and its entry is ready; at any other
/// time, and at an instant not reached yet, it computes them as `R` does. A
/// reference is a function of `t` alone, so the values are the same either
/// way: what changes is only which thread spent the time (about 5 us a
/// step for the paper's path through the inverse kinematics). An instant
/// where `R` fails is never stored: the caller gets `R`'s error by
/// computing it itself.
pub struct Prefetched<R> {
    inner: R,
    period: f64,
    table: Box<[OnceLock<(JointPoint, Vector3<f64>)>]>,
    stop: AtomicBool,
}

impl<R: JointTrajectory> Prefetched<R> {
    /// `inner` with an empty table of `instants` entries `period` s apart.
    pub fn new(inner: R, period: f64, instants: usize) -> Self {
        Prefetched {
            inner,
            period,
            table: (0..instants).map(|_| OnceLock::new()).collect(),
            stop: AtomicBool::new(false),
        }
    }

    /// Computes the table's entries from the first, in order, until the
    /// last, an instant where the reference fails, or [`stop`](Self::stop).
    /// Returns the number of entries it filled.
    pub fn fill(&self) -> usize {
        for (k, slot) in self.table.iter().enumerate() {
            if self.stop.load(Ordering::Relaxed) {
                return k;
            }
            let t = k as f64 * self.period;
            match (self.inner.joint_point(t), self.inner.task_position(t)) {
                (Ok(point), Ok(p)) => {
                    // The reader may have filled nothing: it only reads.
                    let _ = slot.set((point, p));
                }
                _ => return k,
            }
        }
        self.table.len()
    }

    /// Asks [`fill`](Self::fill) to return (the run is over).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// The reference itself.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The table's entry for `t`, if `t` is a sampling instant and its entry is ready.
    #[inline]
    fn ready(&self, t: f64) -> Option<&(JointPoint, Vector3<f64>)> {
        let k = (t / self.period).round();
        if !(k >= 0.0 && k < self.table.len() as f64) {
            return None;
        }
        let k = k as usize;
        if (k as f64 * self.period).to_bits() != t.to_bits() {
            return None;
        }
        self.table[k].get()
    }
}

impl<R: JointTrajectory> JointTrajectory for Prefetched<R> {
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
    fn joint_point(&self, t: f64) -> Result<JointPoint> {
        match self.ready(t) {
            Some((point, _)) => Ok(*point),
            None => self.inner.joint_point(t),
        }
    }
    fn task_position(&self, t: f64) -> Result<Vector3<f64>> {
        match self.ready(t) {
            Some((_, p)) => Ok(*p),
            None => self.inner.task_position(t),
        }
    }
}
