//! Large per-particle and per-pair arrays on transparent huge pages (2 MiB) where the kernel
//! gives them only on request (`/sys/kernel/mm/transparent_hugepage/enabled` = `madvise`, as
//! on this project's test machine; with `always` they get them anyway).
//!
//! Why: a step touches every particle's records and every list pair's entries once, tens of
//! megabytes at 100,000 particles, through 4 KiB pages that the second-level TLB (8 MiB of
//! reach) cannot hold, and the sparse arrays (wall springs) cost a page walk per access.
//! On the settled 100,000 bed, one thread, steps are about 5 % faster with huge pages.
//!
//! The request must precede the first touch of the pages (a page once faulted in stays small
//! until the kernel's background collapse, if ever), so arrays grow here into a fresh
//! allocation that is advised before it is filled. A hint only: no effect on any value.

/// Below this an array does not span a whole huge page worth advising.
const MIN_BYTES: usize = 2 << 20;
const HUGE: usize = 2 << 20;
/// A grown array gets room for 1/HEADROOM more elements.
const HEADROOM: usize = 8;

/// Asks for huge pages for the whole 2 MiB pages inside `len` bytes from `ptr`.
fn advise(ptr: *const u8, len: usize) {
    #[cfg(target_os = "linux")]
    {
        let start = (ptr as usize).div_ceil(HUGE) * HUGE;
        let end = (ptr as usize + len) / HUGE * HUGE;
        if end > start {
            // SAFETY: the range lies inside one live allocation of ours; MADV_HUGEPAGE changes
            // no contents and fails harmlessly (ignored) where unsupported.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, len);
}

/// As `v.resize(n, value)`, but an array of at least `MIN_BYTES` that must grow moves into a
/// fresh allocation advised for huge pages before it is written, with room for `HEADROOM`
/// more: the per-pair arrays follow the pair count, which creeps up from build to build as a
/// bed compacts, and an allocation of the exact size would be made afresh, its new pages
/// zeroed (some 90 MB at 100,000 particles), at nearly every build.
pub(crate) fn resize<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    grow(v, n, value, n / HEADROOM);
}

/// As `resize` with no room to spare: for per-particle arrays of the step engine, which a
/// change of the particle count makes afresh anyway.
pub(crate) fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    grow(v, n, value, 0);
}

fn grow<T: Clone>(v: &mut Vec<T>, n: usize, value: T, spare: usize) {
    let bytes = n.saturating_mul(std::mem::size_of::<T>());
    if n > v.capacity() && bytes < MIN_BYTES {
        // The same room to spare, not `Vec`'s doubling (a grown list would hold twice its pairs).
        v.reserve_exact(n.saturating_add(spare) - v.len());
    } else if n > v.capacity() {
        let room = n.saturating_add(spare);
        let mut fresh: Vec<T> = Vec::with_capacity(room);
        advise(
            fresh.as_ptr() as *const u8,
            room.saturating_mul(std::mem::size_of::<T>()),
        );
        fresh.extend_from_slice(v);
        *v = fresh;
    }
    v.resize(n, value);
}

/// Moves an array made elsewhere (pages already touched) into an advised allocation.
pub(crate) fn rehome<T: Clone>(v: &mut Vec<T>) {
    let bytes = v.len().saturating_mul(std::mem::size_of::<T>());
    if bytes >= MIN_BYTES {
        let mut fresh: Vec<T> = Vec::with_capacity(v.len());
        advise(fresh.as_ptr() as *const u8, bytes);
        fresh.extend_from_slice(v);
        *v = fresh;
    }
}

/// `order.iter().map(|&k| v[k])`, in parallel, into an allocation advised for huge pages.
pub(crate) fn gather<T: Copy + Send + Sync>(v: &[T], order: &[u32]) -> Vec<T> {
    use rayon::prelude::*;
    let mut out = Vec::new();
    if let Some(&first) = v.first() {
        grow(&mut out, order.len(), first, 0);
        out.par_iter_mut()
            .zip(order.par_iter())
            .with_min_len(4096)
            .for_each(|(o, &k)| *o = v[k as usize]);
    }
    out
}

#[cfg(test)]
mod tests {
    /// The helpers change no contents, whatever the size.
    #[test]
    fn resizing_and_rehoming_keep_the_contents() {
        for n in [0usize, 10, 1 << 20] {
            let mut v: Vec<u64> = (0..n as u64).collect();
            super::resize(&mut v, n + 5, 7);
            assert_eq!(v.len(), n + 5);
            assert!(v[..n].iter().enumerate().all(|(i, &x)| x == i as u64));
            assert!(v[n..].iter().all(|&x| x == 7));
            super::rehome(&mut v);
            assert_eq!(v.len(), n + 5);
            assert!(v[..n].iter().enumerate().all(|(i, &x)| x == i as u64) && v[n] == 7);
        }
    }
}
