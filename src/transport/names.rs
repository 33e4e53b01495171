//! Names of runs, nodes and services. iceoryx2 names are machine-wide, so every name carries the
//! run id: two coupled runs on one machine never share a service.

use std::time::{SystemTime, UNIX_EPOCH};

/// A run id unique on this machine: pid, time and a random part (the pid and time alone repeat
/// across containers sharing /dev/shm).
pub fn new_run_id() -> String {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let random: u32 = rand::random();
    format!("{}-{:x}-{random:08x}", std::process::id(), nanos as u64)
}

/// Run ids come from the environment on the solver side: keep them to characters that are safe
/// in iceoryx2 names and file names.
pub fn check_run_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > 64 {
        return Err(format!("run id {id:?} must have 1 to 64 characters"));
    }
    if !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(format!("run id {id:?} may hold only letters, digits, '-' and '_'"));
    }
    Ok(())
}

pub(crate) fn dem_node(run: &str) -> String {
    format!("cfddem/{run}/dem")
}

pub(crate) fn solver_node(run: &str, rank: usize) -> String {
    format!("cfddem/{run}/r{rank}")
}

/// The service `what` (to-solver, to-dem, ev-solver, ev-dem) of one rank.
pub(crate) fn service(run: &str, rank: usize, what: &str) -> String {
    format!("cfddem/{run}/r{rank}/{what}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_are_unique_and_valid() {
        let a = new_run_id();
        let b = new_run_id();
        assert_ne!(a, b);
        check_run_id(&a).unwrap();
        assert!(check_run_id("a/b").is_err());
        assert!(check_run_id("").is_err());
    }
}
