//! Which instruction set the DEM's hot loops use. Every level performs the same IEEE
//! operations in the same order (no FMA contraction, no approximate reciprocals), so the
//! choice changes the speed, never a bit of the results; it exists to compare them.

use std::fmt;

/// The DEM's vector level; `best` is the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdLevel {
    /// Plain SSE2 code (any x86-64, and every other target).
    Baseline,
    /// The contact law four contacts per instruction.
    Avx2,
    /// The contact law eight contacts per instruction, and the contact test of the list's
    /// pairs eight at a time (records transposed, results compressed in registers); the
    /// kernel's inputs and results moved eight contacts at a time (records and transposes).
    Avx512,
}

impl SimdLevel {
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512];

    /// Whether this CPU runs the level.
    pub fn available(self) -> bool {
        match self {
            SimdLevel::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest level this CPU runs, or a lower one named by `CFDDEM_DEM_SIMD` (baseline,
    /// avx2, avx512), to measure what a level is worth. Decided once per process.
    pub fn best() -> SimdLevel {
        static BEST: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| {
            let widest = Self::ALL
                .into_iter()
                .rev()
                .find(|l| l.available())
                .unwrap_or(SimdLevel::Baseline);
            let Ok(text) = std::env::var("CFDDEM_DEM_SIMD") else {
                return widest;
            };
            match Self::parse(&text) {
                Some(asked) if asked.available() => asked,
                // A typo in a measurement must not pass for the level asked for.
                Some(asked) => {
                    eprintln!("warning: CFDDEM_DEM_SIMD={text}: this CPU cannot run {asked}; the DEM uses {widest}");
                    widest
                }
                None => {
                    eprintln!(
                        "warning: CFDDEM_DEM_SIMD={text} is not a level (baseline, avx2, avx512); the DEM uses {widest}"
                    );
                    widest
                }
            }
        })
    }

    pub fn parse(s: &str) -> Option<SimdLevel> {
        Self::ALL
            .into_iter()
            .find(|l| l.to_string() == s.trim().to_ascii_lowercase())
    }
}

impl Default for SimdLevel {
    fn default() -> Self {
        SimdLevel::best()
    }
}

impl fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        })
    }
}
