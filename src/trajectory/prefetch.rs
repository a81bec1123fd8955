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
    instants: usize,
    /// The table in blocks of [`BLOCK`] entries, each allocated and filled by
    /// [`fill`](Self::fill) and published whole: the thread that fills pays
    /// for the memory (its page faults), the reader only for a table of
    /// pointers.
    blocks: Box<[OnceLock<Box<[Entry]>>]>,
    stop: AtomicBool,
}

/// One entry: the joint point and the platform-centre reference.
type Entry = (JointPoint, Vector3<f64>);

/// Entries per block of the table: the first block is ready after about 64
/// reference points (a fraction of a millisecond), the loop computes the
/// few it needs before that itself.
const BLOCK: usize = 64;

impl<R: JointTrajectory> Prefetched<R> {
    /// `inner` with an empty table of `instants` entries `period` s apart.
    pub fn new(inner: R, period: f64, instants: usize) -> Self {
        Prefetched {
            inner,
            period,
            instants,
            blocks: (0..instants.div_ceil(BLOCK))
                .map(|_| OnceLock::new())
                .collect(),
            stop: AtomicBool::new(false),
        }
    }

    /// Computes the table's entries from the first, in order, until the
    /// last, an instant where the reference fails, or [`stop`](Self::stop).
    /// Returns the number of entries it filled.
    pub fn fill(&self) -> usize {
        for (b, slot) in self.blocks.iter().enumerate() {
            if self.stop.load(Ordering::Relaxed) {
                return b * BLOCK;
            }
            let start = b * BLOCK;
            let end = (start + BLOCK).min(self.instants);
            let mut block = Vec::with_capacity(end - start);
            for k in start..end {
                let t = k as f64 * self.period;
                match (self.inner.joint_point(t), self.inner.task_position(t)) {
                    (Ok(point), Ok(p)) => block.push((point, p)),
                    _ => break,
                }
            }
            let filled = start + block.len();
            // Only this method sets a block, once.
            let _ = slot.set(block.into_boxed_slice());
            if filled < end {
                return filled;
            }
        }
        self.instants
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
    fn ready(&self, t: f64) -> Option<&Entry> {
        // The nearest instant (a saturating cast: a negative or NaN time
        // gives 0, which the exact comparison then refuses).
        let k = (t / self.period + 0.5) as usize;
        if k >= self.instants || (k as f64 * self.period).to_bits() != t.to_bits() {
            return None;
        }
        self.blocks[k / BLOCK].get()?.get(k % BLOCK)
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
