//! Counts the particles a case asks for without generating them, and refuses the case when
//! their memory estimate exceeds what the machine has.

use super::budget::{
    available_memory, bytes, memory_estimate, BYTES_PER_PAIR, PAIRS_PER_PARTICLE, STATE_BYTES_PER_PARTICLE,
};
use super::csv_file;
use super::ctx::Ctx;
use super::raw::RawParticles;
use super::validate::Res;
use std::path::PathBuf;

/// Indices are stored as u32 in the neighbour search.
const MAX_PARTICLES: f64 = (u32::MAX - 1) as f64;

pub fn check_budget(ctx: &Ctx, raw: &RawParticles, csv_paths: &[PathBuf]) -> Res<()> {
    // (key, count) per source, as f64 so that [1e5, 1e5, 1e5] cannot overflow.
    let mut parts: Vec<(String, f64)> = Vec::new();
    if !raw.list.is_empty() {
        parts.push(("particles.list".into(), raw.list.len() as f64));
    }
    for (i, path) in csv_paths.iter().enumerate() {
        let rows = csv_file::count_rows(path).unwrap_or(0);
        parts.push((format!("particles.file[{i}].path"), rows as f64));
    }
    for (i, l) in raw.lattice.iter().enumerate() {
        let n = l.count.iter().map(|&c| c as f64).product();
        parts.push((format!("particles.lattice[{i}].count"), n));
    }
    for (i, f) in raw.fill.iter().enumerate() {
        for (j, s) in f.species.iter().enumerate() {
            parts.push((format!("particles.fill[{i}].species[{j}].count"), s.count as f64));
        }
    }
    let total: f64 = parts.iter().map(|p| p.1).sum();
    let (available, source) = available_memory();
    let need = memory_estimate(total).total_bytes;
    if need <= available && total <= MAX_PARTICLES {
        return Ok(());
    }
    let Some((key, biggest)) = parts.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return Ok(());
    };
    Err(ctx
        .err(
            key,
            format!(
                "the case asks for {} particles ({} from here), which need about {} of memory (N × {} B state + N × {} × {} B neighbour pairs), more than the {} available ({source})",
                super::validate::num(total),
                super::validate::num(*biggest),
                bytes(need),
                STATE_BYTES_PER_PARTICLE,
                PAIRS_PER_PARTICLE,
                BYTES_PER_PAIR,
                bytes(available)
            ),
        )
        .hint("reduce the particle count or run on a machine with more memory"))
}
