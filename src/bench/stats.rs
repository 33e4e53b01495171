//! The statistics a benchmark prints beside its timed blocks: median, spread, and whether the
//! host's own speed moved during the run.

/// The middle value (the upper one of an even count); NaN for none.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// (min, max) of the blocks (±∞ reversed for none).
pub fn range(values: &[f64]) -> (f64, f64) {
    let min = values.iter().cloned().fold(f64::MAX, f64::min);
    let max = values.iter().cloned().fold(f64::MIN, f64::max);
    (min, max)
}

/// The order of the series in round `round`: ascending in even rounds, descending in odd ones,
/// so that a steady drift of the host's speed falls alike on every series.
pub fn round_order(round: usize, series: usize) -> Vec<usize> {
    if round % 2 == 0 {
        (0..series).collect()
    } else {
        (0..series).rev().collect()
    }
}

/// max/min − 1 of the blocks (0 for one block): the figure the "≤ 10 %" is about.
pub fn spread(values: &[f64]) -> f64 {
    let (min, max) = range(values);
    if values.is_empty() || !(min > 0.0) {
        return f64::NAN;
    }
    max / min - 1.0
}

/// Per round, `num[r] / den[r]`: two series timed in alternation (so under the same host speed)
/// give a ratio steadier than either.
pub fn ratios(num: &[f64], den: &[f64]) -> Vec<f64> {
    num.iter().zip(den).map(|(a, b)| a / b).collect()
}

/// A sentence when the series of one run moved together by more than `limit` while the ratios of
/// their rounds did not: the host's speed drifted during the run, which the ratios cancel and
/// the absolute figures carry. `series` are the per-round values of each series; None if the
/// run was steady, or the series moved apart (then it is noise, not drift).
pub fn drift_note(series: &[(&str, &[f64])], limit: f64) -> Option<String> {
    let widest = series.iter().map(|(_, v)| spread(v)).fold(0.0, f64::max);
    if series.len() < 2 || !(widest > limit) {
        return None;
    }
    let (_, base) = series[0];
    let ratio_spread = series[1..]
        .iter()
        .map(|(_, v)| spread(&ratios(v, base)))
        .fold(0.0, f64::max);
    if !(ratio_spread < 0.5 * widest) {
        return None;
    }
    let spans: Vec<String> = series
        .iter()
        .map(|(name, v)| format!("{name} {:.0} %", 100.0 * spread(v)))
        .collect();
    Some(format!(
        "the host's speed drifted during this run: the blocks span {} while the per-round ratios to {} span only {:.0} %; the ratios stand, the absolute figures carry the drift",
        spans.join(", "),
        series[0].0,
        100.0 * ratio_spread
    ))
}

/// This process's resident memory in bytes (Linux `VmRSS`), None where it cannot be read.
pub fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_spread_of_blocks() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 3.0);
        assert!(median(&[]).is_nan());
        assert!((spread(&[2.0, 2.2, 2.1]) - 0.1).abs() < 1e-12);
        assert_eq!(spread(&[5.0]), 0.0);
        assert_eq!(range(&[2.0, 1.0, 3.0]), (1.0, 3.0));
        assert_eq!(round_order(0, 3), vec![0, 1, 2]);
        assert_eq!(round_order(1, 3), vec![2, 1, 0]);
    }

    /// Two series that double together drifted; the ratio of their rounds did not move.
    #[test]
    fn series_moving_together_are_drift_and_apart_are_not() {
        let one = [1.0, 1.5, 2.0];
        let two = [1.8, 2.7, 3.6];
        let note = drift_note(&[("1 thread", &one), ("2 threads", &two)], 0.1).expect("drift");
        assert!(
            note.contains("1 thread 100 %") && note.contains("span only 0 %"),
            "{note}"
        );
        let apart = [3.6, 2.7, 1.8];
        assert!(drift_note(&[("1 thread", &one), ("2 threads", &apart)], 0.1).is_none());
        let steady = [1.0, 1.02, 1.01];
        assert!(drift_note(&[("1 thread", &steady), ("2 threads", &steady)], 0.1).is_none());
    }

    #[test]
    fn this_process_has_resident_memory() {
        assert!(resident_bytes().is_some_and(|b| b > 1 << 20));
    }
}
