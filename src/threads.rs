//! The worker pool of a run or a benchmark, with its threads optionally pinned, each to one CPU
//! of the process's affinity set.
//!
//! Why pin: the DEM step gives each thread the same particles in every step (`dem::step::team`),
//! so their records live in that thread's core's cache; a scheduler that moves the thread to
//! the other core leaves them behind, and the step's time then swings from block to block. MPI
//! peers (LIGGGHTS, OpenFOAM) are bound to cores by Open MPI's default for the same reason.
//! Why not always: two pinned processes on one machine would share the same first CPUs while
//! the others idle, so only a benchmark (which owns the machine) pins by default;
//! `CFDDEM_PIN=1` pins a run's pool too, `CFDDEM_PIN=0` turns it off everywhere.

/// A rayon pool of `threads` threads, pinned if `pin` (after `CFDDEM_PIN`) and the process may
/// run on at least `threads` CPUs; otherwise left to the scheduler.
pub fn pool(threads: usize, pin_by_default: bool) -> Result<rayon::ThreadPool, String> {
    let pin = match std::env::var("CFDDEM_PIN").as_deref() {
        Ok("1") => true,
        Ok("0") => false,
        _ => pin_by_default,
    };
    let cpus = if pin { allowed_cpus() } else { Vec::new() };
    let mut builder = rayon::ThreadPoolBuilder::new().num_threads(threads);
    if pin && cpus.len() >= threads.max(1) {
        builder = builder.start_handler(move |index| pin_to(cpus[index % cpus.len()]));
    }
    builder
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))
}

/// The CPUs this process may run on, in increasing order (empty where it cannot be read).
fn allowed_cpus() -> Vec<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity fills it for this
        // thread (0), and CPU_ISSET reads only inside it.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
                return Vec::new();
            }
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect()
        }
    }
    #[cfg(not(target_os = "linux"))]
    Vec::new()
}

/// Binds the calling thread to `cpu` (a hint: failure leaves it unbound).
fn pin_to(cpu: usize) {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: as above; the set holds one CPU of the process's own set.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cpu;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pinned pool's threads run on one CPU each, distinct, of the process's set (where the
    /// set has at least two); an unpinned pool's threads keep the whole set.
    #[test]
    fn pinned_threads_sit_on_distinct_cpus() {
        let cpus = allowed_cpus();
        if cpus.len() < 2 {
            return;
        }
        let on = |pool: &rayon::ThreadPool| -> Vec<Vec<usize>> {
            let mut seen = std::sync::Mutex::new(Vec::new());
            pool.broadcast(|_| seen.lock().unwrap().push(allowed_cpus()));
            let mut sets = std::mem::take(seen.get_mut().unwrap());
            sets.sort();
            sets
        };
        if std::env::var("CFDDEM_PIN").as_deref() != Ok("0") {
            assert_eq!(on(&pool(2, true).unwrap()), vec![vec![cpus[0]], vec![cpus[1]]]);
        }
        if std::env::var("CFDDEM_PIN").as_deref() != Ok("1") {
            assert_eq!(on(&pool(2, false).unwrap()), vec![cpus.clone(), cpus.clone()]);
        }
    }
}
