//! One parallel region for a run of DEM steps (`region`): every thread of the current rayon
//! pool runs the steps on its own slice of the particles, with a spin barrier between the
//! phases.
//!
//! Why not one rayon `par_chunks` per phase: on the 10,000-particle bed a streaming phase then
//! takes longer on 2 threads than on 1. Each such call costs a wake-up of the sleeping worker
//! (tens of µs in a VM, several times per 1.2 ms step), and the work-stealing split hands a
//! particle range to whichever thread comes first, so its arrays are as often as not in the
//! other core's cache. Here each thread wakes once per region and keeps the same particles in
//! every phase and every step.
//!
//! The split decides only who computes what, never what is computed: results are the same bits
//! for any thread count.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A reusable barrier for the threads of one region: spins (the wait between two phases is
/// microseconds), and after ~1,000 spins (tens of µs) yields the core at every check, so that
/// with more threads than cores the thread being waited for gets to run.
struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            // The others spin on `generation` until the store below, so none touches
            // `arrived` before it is reset.
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            if spins < 1_000 {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// One thread's view of the region.
pub(crate) struct Member<'a> {
    pub index: usize,
    pub count: usize,
    barrier: Option<&'a SpinBarrier>,
}

impl Member<'_> {
    /// Waits until every member has reached this point: the writes of the phase before are
    /// then visible to all.
    pub fn sync(&self) {
        if let Some(b) = self.barrier {
            b.wait();
        }
    }

    /// This member's part of 0..n (contiguous, in member order).
    pub fn share(&self, n: usize) -> Range<usize> {
        n * self.index / self.count..n * (self.index + 1) / self.count
    }

    /// This member's part of the items 0..n = offsets.len() - 1, balanced by the work
    /// `offsets[i + 1] - offsets[i]` of each item plus `per_item`.
    #[cfg(test)]
    pub fn share_weighted(&self, offsets: &[u32], per_item: u64) -> Range<usize> {
        weighted_cut(offsets, per_item, self.index, self.count)
            ..weighted_cut(offsets, per_item, self.index + 1, self.count)
    }
}

/// Where member m of `count` starts in the items 0..n = offsets.len() - 1 shared by the work
/// `offsets[i + 1] - offsets[i] + per_item` of each item (m = count: n).
pub(crate) fn weighted_cut(offsets: &[u32], per_item: u64, m: usize, count: usize) -> usize {
    let n = offsets.len().saturating_sub(1);
    if m == 0 || n == 0 {
        return 0;
    }
    if m >= count {
        return n;
    }
    let total = offsets[n] as u64 + per_item * n as u64;
    // First item whose cumulative work reaches the member's start.
    let target = total * m as u64 / count as u64;
    let (mut lo, mut hi) = (0usize, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if offsets[mid] as u64 + per_item * mid as u64 >= target {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// Runs `body` once on every thread of the current rayon pool, concurrently. Must not be called
/// from inside a task another pool thread waits on (the DEM step is called from the run loop).
pub(crate) fn run(body: impl Fn(&Member) + Sync) {
    let threads = rayon::current_num_threads();
    if threads == 1 {
        return body(&Member {
            index: 0,
            count: 1,
            barrier: None,
        });
    }
    let barrier = SpinBarrier {
        threads,
        arrived: AtomicUsize::new(0),
        generation: AtomicUsize::new(0),
    };
    rayon::broadcast(|ctx| {
        body(&Member {
            index: ctx.index(),
            count: ctx.num_threads(),
            barrier: Some(&barrier),
        })
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_range_once_in_order() {
        let offsets: Vec<u32> = (0..=1000u32).map(|i| i * i / 100).collect();
        for count in 1..6 {
            let mut next = 0;
            let mut next_w = 0;
            for index in 0..count {
                let m = Member {
                    index,
                    count,
                    barrier: None,
                };
                let r = m.share(1000);
                assert_eq!(r.start, next);
                next = r.end;
                let w = m.share_weighted(&offsets, 4);
                assert_eq!(w.start, next_w);
                next_w = w.end;
            }
            assert_eq!((next, next_w), (1000, 1000));
        }
    }

    #[test]
    fn weighted_shares_balance_the_work() {
        // Work grows as i²: equal item counts would give the last of 2 members 7/8 of it.
        let offsets: Vec<u32> = (0..=1000u32).map(|i| i * i).collect();
        let work = |r: Range<usize>| offsets[r.end] as f64 - offsets[r.start] as f64;
        let total = offsets[1000] as f64;
        for index in 0..2 {
            let r = Member {
                index,
                count: 2,
                barrier: None,
            }
            .share_weighted(&offsets, 0);
            assert!((work(r) / total - 0.5).abs() < 0.01);
        }
    }

    #[test]
    fn the_barrier_orders_phases_across_threads() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let slots: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        let seen = AtomicUsize::new(0);
        pool.install(|| {
            run(|m| {
                for round in 1..=50 {
                    slots[m.index].store(round, Ordering::Relaxed);
                    m.sync();
                    // Every member wrote this round before anyone reads it.
                    if slots.iter().all(|s| s.load(Ordering::Relaxed) == round) {
                        seen.fetch_add(1, Ordering::Relaxed);
                    }
                    m.sync();
                }
            })
        });
        assert_eq!(seen.load(Ordering::Relaxed), 150);
    }
}
