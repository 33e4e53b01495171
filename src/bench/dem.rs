//! `cfddem bench dem`: the dem-bed case (docs/cases.md) — a lattice of 1 mm spheres settled into a
//! dense bed, then timed with no output. Optionally runs LIGGGHTS on the same set-up
//! (benches/peers/liggghts-dem-bed.sh) on the same cores and prints the ratio.

use super::stats;
use crate::assemble;
use crate::dem::{DemState, DemWorld, MemoryReport};
use crate::scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Lattice spacing a = 1.1 d, d = 1 mm.
const A: f64 = 1.1e-3;

/// nx × ny × 25 with nx ≤ ny, nx·ny = N/25 (10,000 → 20 × 20, 100,000 → 50 × 80 as in docs/cases.md).
pub fn lattice_for(particles: usize) -> [usize; 3] {
    match particles {
        10_000 => [20, 20, 25],
        100_000 => [50, 80, 25],
        n => {
            let layer = n.div_ceil(25).max(1);
            let nx = (layer as f64).sqrt().floor().max(1.0) as usize;
            [nx, layer.div_ceil(nx), 25]
        }
    }
}

/// The dem-bed case file for a lattice of `n` sites (`openfoam-case/dem-bed/case.toml` is this
/// text for 20 × 20 × 25; a test keeps the two equal).
pub fn case_text(n: [usize; 3], end_steps: u64) -> String {
    let [nx, ny, nz] = n;
    lattice_case_text(&LatticeCase {
        name: "dem-bed",
        header: format!(
            r#"# DEM benchmark bed (docs/cases.md, "dem-bed"); the same set-up as
# benches/peers/liggghts/dem-bed-settle.in: {nx} x {ny} x {nz} spheres of d = 1 mm on a lattice of spacing
# 1.1 d, random velocities in ±0.05 m/s, settling in a closed box. LIGGGHTS damping form, so the
# two codes integrate the same equations.
"#
        ),
        n,
        spacing: A,
        random_velocity: 0.05,
        end_steps,
    })
}

/// A DEM benchmark set-up on a lattice of the dem-bed material (d = 1 mm glass, LIGGGHTS damping,
/// dt 1e-5, skin 0.2 mm): what differs between the dem-bed and the pour.
pub struct LatticeCase {
    pub name: &'static str,
    /// Comment lines at the top of the file, each starting with `#` and ending with a newline.
    pub header: String,
    pub n: [usize; 3],
    /// Lattice spacing a in m; the first site is at a/2 from the walls.
    pub spacing: f64,
    /// Half-width in m/s of the seeded uniform random velocity per component.
    pub random_velocity: f64,
    pub end_steps: u64,
}

/// The box of a lattice case, from the origin: [nx·a, ny·a, (nz + 2)·a], so that the lattice
/// has a/2 to the side walls and the floor and 2.5 a to the lid.
pub fn lattice_box(n: [usize; 3], spacing: f64) -> [f64; 3] {
    [
        n[0] as f64 * spacing,
        n[1] as f64 * spacing,
        (n[2] + 2) as f64 * spacing,
    ]
}

pub fn lattice_case_text(c: &LatticeCase) -> String {
    let [nx, ny, nz] = c.n;
    let [lx, ly, lz] = lattice_box(c.n, c.spacing);
    format!(
        r#"{header}name = "{name}"
seed = 1

[domain]
min = [0.0, 0.0, 0.0]
max = [{lx}, {ly}, {lz}]
gravity = [0.0, 0.0, -9.81]
wall_material = "glass"

[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.5

[[particles.lattice]]
material = "glass"
diameter = 0.001
origin = [{h}, {h}, {h}]
spacing = {a}
count = [{nx}, {ny}, {nz}]
random_velocity = {rv}

[time]
end = {end}
dt = 1.0e-5
output_interval = 0.01

[dem]
damping = "liggghts"
skin = 0.0002
"#,
        header = c.header,
        name = c.name,
        lx = toml_float(lx),
        ly = toml_float(ly),
        lz = toml_float(lz),
        h = toml_float(0.5 * c.spacing),
        a = toml_float(c.spacing),
        rv = toml_float(c.random_velocity),
        end = toml_float(c.end_steps as f64 * 1.0e-5),
    )
}

/// A float for a case file, rounded to 12 significant digits (0.022, not 0.022000000000000002).
fn toml_float(v: f64) -> String {
    let s = format!("{:.12e}", v);
    let r: f64 = s.parse().unwrap_or(v);
    let t = format!("{r}");
    if t.contains('.') || t.contains('e') {
        t
    } else {
        format!("{t}.0")
    }
}

pub struct DemBenchResult {
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub seconds: f64,
    pub particle_steps_per_second: f64,
    pub contacts: usize,
}

/// The dem-bed after `settle` steps. The team size only says who computes what: the state is
/// the same bits whatever `threads` is, so one settled bed serves every team of the run.
pub fn settled(n: [usize; 3], threads: usize, settle: u64, timed: u64) -> Result<DemState, String> {
    let text = case_text(n, settle + timed);
    let scene = scene::load_str(&text, Path::new("dem-bed/case.toml")).map_err(|e| e.to_string())?;
    let pool = team_pool(threads)?;
    pool.install(|| {
        let mut world = assemble::dem_world(&scene, scene.time_step())?;
        // CFDDEM_DEM_SNAPSHOT=file: the settled state is read from the file if it exists (no
        // settling), else settled and written there. For instruction counts under callgrind: the
        // timed steps then start from the same bed whatever the code version (contact springs
        // start at zero: the first steps rebuild them).
        let snapshot = std::env::var_os("CFDDEM_DEM_SNAPSHOT").map(PathBuf::from);
        match &snapshot {
            Some(path) if path.exists() => read_snapshot(path, &mut world.state.particles)?,
            _ => {
                world.run_steps(settle);
                if let Some(path) = &snapshot {
                    write_snapshot(path, &world.state.particles)?;
                }
            }
        }
        world.check_faults().map_err(|e| e.to_string())?;
        Ok(world.state)
    })
}

pub fn team_pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    // A benchmark owns the machine: its threads are pinned, as MPI binds the peer's ranks.
    crate::threads::pool(threads, true)
}

/// Times `steps` steps of `world` on the current pool and prints the block's line and where
/// the time of thread 0 went.
pub fn time_block(world: &mut DemWorld, threads: usize, steps: u64) -> Result<DemBenchResult, String> {
    world.reset_phase_times();
    let t0 = Instant::now();
    world.run_steps(steps);
    let seconds = t0.elapsed().as_secs_f64();
    world.check_faults().map_err(|e| e.to_string())?;
    let contacts = world.state.contact_count();
    let np = world.state.particles.len();
    print_split(world, seconds, contacts);
    let r = DemBenchResult {
        particles: np,
        threads,
        steps,
        seconds,
        particle_steps_per_second: np as f64 * steps as f64 / seconds,
        contacts,
    };
    println!(
        "cfddem particles={} steps={} threads={} seconds={:.3} particle_steps_per_second={:.4e} contacts={}",
        r.particles, r.steps, r.threads, r.seconds, r.particle_steps_per_second, r.contacts
    );
    Ok(r)
}

/// The `split (thread 0)` line on stderr: where the block's `seconds` went, and the list and
/// contact densities at its end.
pub fn print_split(world: &crate::dem::DemWorld, seconds: f64, contacts: usize) {
    let np = world.state.particles.len();
    let pt = world.phase_times();
    let near = world.near_list_report();
    eprintln!(
        "  split (thread 0): sweep {:.0} %, deferred sums and late particles {:.0} % ({} deferred, {:?} late), neighbour check/build {:.0} % ({} builds), first half-steps and waits {:.0} %; {:.2} list pairs, {:.2} near pairs ({} near-list builds) and {:.2} contacts per particle",
        100.0 * pt.pairs / seconds,
        100.0 * pt.sums / seconds,
        world.deferred_particles(),
        world.late_particles(),
        100.0 * pt.neighbours / seconds,
        world.state.neighbours.builds,
        100.0 * pt.integrate / seconds,
        world.state.neighbours.pair_count() as f64 / np as f64,
        near.1 as f64 / np as f64,
        near.0,
        contacts as f64 / np as f64
    );
}

/// The medians of each thread count's blocks with their spreads, the ratios to LIGGGHTS and the
/// scaling over the first thread count (both as medians of the rounds' ratios), and a note if
/// the host drifted: `ours[k]` and `theirs[k]` are the blocks of `threads[k]`, round by round.
pub fn report(np: usize, threads: &[usize], ours: &[Vec<f64>], theirs: &[Vec<f64>], with_liggghts: bool) {
    let repeats = ours.first().map_or(0, |v| v.len());
    let mut series: Vec<(String, Vec<f64>)> = Vec::new();
    for (k, &t) in threads.iter().enumerate() {
        let a = &ours[k];
        println!(
            "median cfddem {np} particles, {t} thread(s): {:.4e} particle-steps/s over {repeats} runs, spread {:.1} % ({:.4e} … {:.4e})",
            stats::median(a),
            100.0 * stats::spread(a),
            stats::range(a).0,
            stats::range(a).1
        );
        series.push((format!("cfddem {t} thread(s)"), a.clone()));
        if with_liggghts {
            let b = &theirs[k];
            println!(
                "median LIGGGHTS {t} rank(s): {:.4e} particle-steps/s over {repeats} runs, spread {:.1} %",
                stats::median(b),
                100.0 * stats::spread(b)
            );
            let per_round = stats::ratios(a, b);
            println!(
                "ratio cfddem/LIGGGHTS at {t} thread(s) vs {t} rank(s): {:.2} (per round {:.2} … {:.2})",
                stats::median(a) / stats::median(b),
                stats::range(&per_round).0,
                stats::range(&per_round).1
            );
            series.push((format!("LIGGGHTS {t} rank(s)"), b.clone()));
        }
    }
    let codes: &[(&str, &str, &[Vec<f64>])] = if with_liggghts {
        &[("cfddem", "thread(s)", ours), ("LIGGGHTS", "rank(s)", theirs)]
    } else {
        &[("cfddem", "thread(s)", ours)]
    };
    for k in 1..threads.len() {
        let (t, t0) = (threads[k], threads[0]);
        for (code, unit, blocks) in codes {
            let per_round = stats::ratios(&blocks[k], &blocks[0]);
            let (lo, hi) = stats::range(&per_round);
            println!(
                "scaling {code} {t} vs {t0} {unit}: {:.2}× (median of the rounds; {lo:.2} … {hi:.2})",
                stats::median(&per_round)
            );
        }
    }
    let refs: Vec<(&str, &[f64])> = series.iter().map(|(s, v)| (s.as_str(), v.as_slice())).collect();
    if let Some(note) = stats::drift_note(&refs, 0.1) {
        println!("note: {note}");
    }
}

/// Each world's arrays after its first block (its workspace in use), and the process's resident
/// growth since before the bed was assembled, per particle and world.
fn print_memory(teams: &[(usize, rayon::ThreadPool, DemWorld)], np: usize, before: Option<u64>) {
    for (t, _, world) in teams {
        let m: MemoryReport = world.memory();
        println!(
            "memory at {t} thread(s): {:.0} bytes per particle in the world's arrays ({})",
            m.total() as f64 / np.max(1) as f64,
            m.per_particle(np)
        );
    }
    if let (Some(a), Some(b)) = (before, stats::resident_bytes()) {
        println!(
            "memory resident: {:.0} bytes per particle and world ({} world(s) alive)",
            b.saturating_sub(a) as f64 / (np.max(1) * teams.len().max(1)) as f64,
            teams.len()
        );
    }
}

/// Position, velocity, spin of every particle as raw f64 bits (little endian).
fn write_snapshot(path: &Path, p: &crate::dem::Particles) -> Result<(), String> {
    let mut bytes = Vec::with_capacity(p.len() * 72);
    for i in 0..p.len() {
        for v in [&p.position[i], &p.velocity[i], &p.spin[i]] {
            v.iter()
                .for_each(|c| bytes.extend_from_slice(&c.to_bits().to_le_bytes()));
        }
    }
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn read_snapshot(path: &Path, p: &mut crate::dem::Particles) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if bytes.len() != p.len() * 72 {
        return Err(format!("{} does not hold {} particles", path.display(), p.len()));
    }
    let mut words = bytes
        .chunks_exact(8)
        .map(|b| f64::from_bits(u64::from_le_bytes(b.try_into().unwrap_or_default())));
    for i in 0..p.len() {
        for v in [&mut p.position[i], &mut p.velocity[i], &mut p.spin[i]] {
            v.iter_mut().for_each(|c| *c = words.next().unwrap_or_default());
        }
        p.velocity_predicted[i] = p.velocity[i];
        p.spin_predicted[i] = p.spin[i];
    }
    Ok(())
}

/// A peer script of benches/peers/.
pub fn peer_script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("benches/peers")
        .join(name)
}

/// Runs a LIGGGHTS peer script with `args`, prints its result line (the last line starting with
/// `LIGGGHTS `) and returns it.
pub fn run_liggghts_script(script: &Path, args: &[String]) -> Result<String, String> {
    let out = std::process::Command::new("bash")
        .arg(script)
        .args(args)
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot start the LIGGGHTS peer script {}: {e}", script.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!("the LIGGGHTS peer script failed ({}): {text}", out.status));
    }
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with("LIGGGHTS "))
        .ok_or("the LIGGGHTS peer script printed no result line")?;
    println!("{line}");
    Ok(line.to_string())
}

/// The number after `key=` in a result line.
pub fn field(line: &str, key: &str) -> Result<f64, String> {
    line.split_whitespace()
        .find_map(|f| f.strip_prefix(key)?.strip_prefix('='))
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| format!("cannot read {key} from: {line}"))
}

/// Runs the LIGGGHTS peer script and returns its particle-steps per second.
pub fn liggghts(n: [usize; 3], ranks: usize, settle: u64, steps: u64) -> Result<f64, String> {
    let args = [n[0], n[1], n[2], settle as usize, steps as usize, ranks].map(|v| v.to_string());
    let line = run_liggghts_script(&peer_script("liggghts-dem-bed.sh"), &args)?;
    field(&line, "particle_steps_per_second")
}

/// Settles the bed once, then times `repeats` rounds; a round is one block per thread count
/// (and, with `with_liggghts`, LIGGGHTS's block after each), in ascending order in even
/// rounds and descending in odd ones, so that a drift of the host's speed during the run hits
/// every series alike. Prints the medians with their spreads, the ratios and the scaling.
pub fn run(
    particles: usize,
    threads: &[usize],
    settle: u64,
    steps: u64,
    repeats: usize,
    with_liggghts: bool,
) -> Result<(), String> {
    let n = lattice_for(particles);
    let cpu = super::cpu_model();
    println!(
        "cfddem bench dem: {} x {} x {} = {} particles, settle {settle} steps, time {steps} steps; {cpu}; DEM kernels {}",
        n[0],
        n[1],
        n[2],
        n[0] * n[1] * n[2],
        crate::dem::SimdLevel::best()
    );
    let repeats = repeats.max(1);
    let most = threads.iter().copied().max().unwrap_or(1);
    let resident_before = stats::resident_bytes();
    let state = settled(n, most, settle, steps * repeats as u64)?;
    let np = state.particles.len();
    let mut teams = Vec::with_capacity(threads.len());
    for &t in threads {
        teams.push((t, team_pool(t)?, DemWorld::from_state(state.clone())));
    }
    drop(state);
    let mut ours = vec![Vec::new(); threads.len()];
    let mut theirs = vec![Vec::new(); threads.len()];
    for round in 0..repeats {
        for k in stats::round_order(round, teams.len()) {
            let (t, pool, world) = &mut teams[k];
            let r = pool.install(|| time_block(world, *t, steps))?;
            ours[k].push(r.particle_steps_per_second);
            if with_liggghts {
                theirs[k].push(liggghts(n, *t, settle, steps)?);
            }
        }
        if round == 0 {
            print_memory(&teams, np, resident_before);
        }
    }
    // CFDDEM_DEM_SNAPSHOT_OUT=file: the final state, to compare code versions bit for bit
    // (every team ran the same steps from the same bed, so any team's state is the one).
    if let (Some(path), Some((_, _, world))) = (std::env::var_os("CFDDEM_DEM_SNAPSHOT_OUT"), teams.first()) {
        write_snapshot(Path::new(&path), &world.state.particles)?;
    }
    report(np, threads, &ours, &theirs, with_liggghts);
    Ok(())
}
