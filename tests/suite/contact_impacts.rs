//! Normal and oblique impacts against Hertz and Mindlin theory (docs/physics.md §3).

use crate::common;
use cfddem::dem::{Particles, PlaneWall, Vec3};
use cfddem::scene::DampingModel;
use common::*;

const R: f64 = 1.0e-3;

struct Impact {
    duration: f64,
    max_overlap: f64,
    /// Outgoing normal speed / incoming.
    ratio: f64,
    /// Normal and tangential impulse on the (first) sphere.
    impulse_n: f64,
    impulse_t: f64,
    /// Final spin of the (first) sphere about y.
    spin_y: f64,
    vx_out: f64,
}

fn hertz_duration(m: f64, r: f64, e: f64, v: f64) -> f64 {
    2.868 * (m * m / (r * e * e * v)).powf(0.2)
}
fn hertz_overlap(m: f64, r: f64, e: f64, v: f64) -> f64 {
    (15.0 * m * v * v / (16.0 * e * r.sqrt())).powf(0.4)
}

/// A sphere hits the wall z = 0 at speed `vn` (normal) and `vt` (along x), resolved with
/// `steps_per_contact` steps of the undamped Hertz contact time.
fn wall_impact(law: cfddem::dem::ContactLaw, vn: f64, vt: f64, steps_per_contact: f64) -> Impact {
    let mut p = Particles::default();
    p.push(
        Vec3::new(0.0, 0.0, R * 1.000001),
        Vec3::new(vt, 0.0, -vn),
        Vec3::zeros(),
        R,
        Glass::RHO,
        0,
    );
    let m = p.mass[0];
    let tc = hertz_duration(m, R, law.e_star, vn);
    let dt = tc / steps_per_contact;
    let wall = PlaneWall {
        point: Vec3::zeros(),
        normal: Vec3::new(0.0, 0.0, 1.0),
        material: 0,
    };
    let mut w = world(p, vec![wall], law, dt, Vec3::repeat(-1.0), Vec3::repeat(1.0));
    run_impact(&mut w, vn, |w| {
        (
            w.state.particles.velocity[0],
            w.state.particles.spin[0].y,
            R - w.state.particles.position[0].z,
        )
    })
}

/// Two equal spheres approach along z at relative speed `vn`.
fn pair_impact(law: cfddem::dem::ContactLaw, vn: f64, steps_per_contact: f64) -> Impact {
    let mut p = Particles::default();
    p.push(
        Vec3::new(0.0, 0.0, -R * 1.000001),
        Vec3::new(0.0, 0.0, 0.5 * vn),
        Vec3::zeros(),
        R,
        Glass::RHO,
        0,
    );
    p.push(
        Vec3::new(0.0, 0.0, R * 1.000001),
        Vec3::new(0.0, 0.0, -0.5 * vn),
        Vec3::zeros(),
        R,
        Glass::RHO,
        0,
    );
    let m_eff = 0.5 * p.mass[0];
    let tc = hertz_duration(m_eff, 0.5 * R, law.e_star, vn);
    let mut w = world(
        p,
        vec![],
        law,
        tc / steps_per_contact,
        Vec3::repeat(-1.0),
        Vec3::repeat(1.0),
    );
    // Report the second sphere (moving in −z, as the wall case) so the formulas read the same.
    run_impact(&mut w, vn, |w| {
        let rel = w.state.particles.velocity[1] - w.state.particles.velocity[0];
        (
            rel,
            0.0,
            2.0 * R - (w.state.particles.position[1].z - w.state.particles.position[0].z),
        )
    })
}

fn run_impact<F: Fn(&cfddem::dem::DemWorld) -> (Vec3, f64, f64)>(
    w: &mut cfddem::dem::DemWorld,
    vn: f64,
    probe: F,
) -> Impact {
    let m0 = w.state.particles.mass[0];
    let v0 = w.state.particles.velocity[0];
    let mut started: Option<f64> = None;
    let mut duration = 0.0;
    let mut max_overlap: f64 = 0.0;
    for _ in 0..10_000_000u64 {
        let t_before = w.state.time;
        w.step();
        let (_, _, overlap) = probe(w);
        let in_contact = w.state.pair_overlap.iter().any(|&d| d > 0.0)
            || w.state
                .walls
                .iter()
                .any(|wall| wall.overlap(&w.state.particles.position[0], w.state.particles.radius[0]) > 0.0);
        max_overlap = max_overlap.max(overlap);
        if in_contact && started.is_none() {
            // Contact began inside this step; interpolate its start from the gap.
            started = Some(t_before);
        }
        if !in_contact && started.is_some() {
            duration = w.state.time - started.unwrap();
            break;
        }
    }
    let (v, spin_y, _) = probe(w);
    let dv = w.state.particles.velocity[0] - v0;
    Impact {
        duration,
        max_overlap,
        ratio: v.z / vn,
        impulse_n: m0 * dv.z,
        impulse_t: m0 * dv.x,
        spin_y,
        vx_out: v.x,
    }
}

/// Contact duration and largest overlap of an elastic impact equal Hertz's within 1 %.
fn assert_hertz(imp: &Impact, m_eff: f64, r_eff: f64, e_star: f64, v: f64) {
    let tc = hertz_duration(m_eff, r_eff, e_star, v);
    let dmax = hertz_overlap(m_eff, r_eff, e_star, v);
    assert!(
        rel_err(imp.duration, tc) < 0.01,
        "v={v}: duration {} vs Hertz {tc}",
        imp.duration
    );
    assert!(
        rel_err(imp.max_overlap, dmax) < 0.01,
        "v={v}: overlap {} vs Hertz {dmax}",
        imp.max_overlap
    );
}

#[test]
fn elastic_sphere_wall_duration_and_overlap_match_hertz() {
    // Tolerance 1 % (issue 2 §5). Resolution 400 steps per contact: the step error is ≪ 1 %.
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    for &v in &[0.01, 0.1, 1.0] {
        let law = law(es, gs, 1.0, 0.0, DampingModel::Exact);
        let imp = wall_impact(law, v, 0.0, 400.0);
        let m = Glass::RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
        assert_hertz(&imp, m, R, es, v);
        assert!(rel_err(imp.ratio, 1.0) < 1e-3, "elastic rebound ratio {}", imp.ratio);
    }
}

#[test]
fn elastic_sphere_sphere_duration_and_overlap_match_hertz() {
    let (es, gs) = same_material_moduli(Glass::E, Glass::NU);
    for &v in &[0.01, 0.1, 1.0] {
        let imp = pair_impact(law(es, gs, 1.0, 0.0, DampingModel::Exact), v, 400.0);
        let m = Glass::RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
        assert_hertz(&imp, 0.5 * m, 0.5 * R, es, v);
    }
}

#[test]
fn damped_rebound_ratio_equals_restitution() {
    // Tolerance 1 % for e in 0.1 … 0.95 and impact speeds over two decades (0.01 … 1 m/s),
    // sphere-wall and sphere-sphere, at 200 steps per contact (the error there is ≤ 0.3 %; at 100 it reaches 1.1 % for e = 0.1). The discretisation error is
    // second order (see `explore_resolution`); at low e it is amplified because the rebound is a
    // small difference of large impulses, so e = 0.01 needs 400 steps per contact for 1 %.
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    let (ps, pg) = same_material_moduli(Glass::E, Glass::NU);
    for &(e, steps) in &[
        (0.01, 400.0),
        (0.1, 200.0),
        (0.3, 200.0),
        (0.5, 200.0),
        (0.7, 200.0),
        (0.9, 200.0),
        (0.95, 200.0),
    ] {
        for &v in &[0.01, 0.1, 1.0] {
            let wall = wall_impact(law(es, gs, e, 0.0, DampingModel::Exact), v, 0.0, steps);
            assert!(
                rel_err(wall.ratio, e) < 0.01,
                "wall e={e} v={v}: rebound {}",
                wall.ratio
            );
            let pair = pair_impact(law(ps, pg, e, 0.0, DampingModel::Exact), v, steps);
            assert!(
                rel_err(pair.ratio, e) < 0.01,
                "pair e={e} v={v}: rebound {}",
                pair.ratio
            );
        }
    }
}

#[test]
fn liggghts_damping_option_rebounds_near_e() {
    // The LIGGGHTS form (tension allowed) is exact in continuous time (restitution.rs); with our
    // integrator it is within 1 % at 100 steps per contact.
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    for &e in &[0.1, 0.3, 0.5, 0.9] {
        let imp = wall_impact(law(es, gs, e, 0.0, DampingModel::Liggghts), 0.1, 0.0, 100.0);
        assert!(rel_err(imp.ratio, e) < 0.01, "e={e}: rebound {}", imp.ratio);
    }
}

#[test]
#[ignore]
fn explore_resolution() {
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    for &e in &[0.01, 0.1, 0.3, 0.9] {
        for &n in &[25.0, 50.0, 100.0, 200.0, 400.0, 1000.0] {
            let a = wall_impact(law(es, gs, e, 0.0, DampingModel::Exact), 0.1, 0.0, n);
            let b = wall_impact(law(es, gs, e, 0.0, DampingModel::Liggghts), 0.1, 0.0, n);
            println!(
                "e={e} N={n}: exact {:.5} ({:+.2}%) liggghts {:.5} ({:+.2}%)",
                a.ratio,
                100.0 * (a.ratio / e - 1.0),
                b.ratio,
                100.0 * (b.ratio / e - 1.0)
            );
        }
    }
}

#[test]
fn gross_sliding_tangential_impulse_is_mu_times_normal_impulse() {
    // Tolerance 1 %. Sliding throughout needs v_t > 7/2 μ (1 + e) v_n at the contact point;
    // we use ten times that.
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    for &(mu, e) in &[(0.3, 0.9), (0.1, 0.5), (0.5, 1.0)] {
        let vn = 0.1;
        let vt = 10.0 * 3.5 * mu * (1.0 + e) * vn;
        let imp = wall_impact(law(es, gs, e, mu, DampingModel::Exact), vn, vt, 400.0);
        let ratio = imp.impulse_t.abs() / imp.impulse_n.abs();
        assert!(rel_err(ratio, mu) < 0.01, "mu={mu} e={e}: J_t/J_n = {ratio}");
        // Sliding friction spins the sphere up: ω = r J_t / I, a consistency check on the torque.
        let m = Glass::RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
        let spin = R * imp.impulse_t.abs() / (0.4 * m * R * R);
        assert!(rel_err(imp.spin_y, spin) < 1e-6, "spin {} vs {}", imp.spin_y, spin);
    }
}

/// Mindlin theory of an elastic oblique impact on a wall in the form DEM uses (Maw, Barber &
/// Fawcett 1976, with the no-slip spring of Mindlin and the Coulomb cut-off): the contact
/// point's tangential displacement x obeys m_t ẍ = −S_t(δ) x with m_t = 2m/7 (a sphere free to
/// spin) while |S_t x| ≤ μ F_n, beside the Hertz normal motion. Integrated here on its own, with
/// a 4-variable RK4 at 200,000 steps per contact, independent of the DEM pipeline. Returns the
/// rebound tangential velocity of the contact point over the incoming one, and the fraction of
/// the contact time spent sliding.
fn mindlin_reference(e_star: f64, g_star: f64, m: f64, r: f64, vn: f64, vt: f64, mu: f64) -> (f64, f64) {
    let m_t = 2.0 * m / 7.0;
    let tc = hertz_duration(m, r, e_star, vn);
    let h = tc / 200_000.0;
    // State: δ, δ̇, x, u (u = contact-point tangential velocity, u0 = 1 per unit tan θ · vn).
    let acc = |d: f64, x: f64| -> (f64, f64) {
        if d <= 0.0 {
            return (0.0, 0.0);
        }
        let sq = (r * d).sqrt();
        (-(4.0 / 3.0) * e_star * sq * d / m, -8.0 * g_star * sq * x / m_t)
    };
    let (mut d, mut dv, mut x, mut u) = (0.0, vn, 0.0, vt);
    let (mut steps, mut sliding) = (0u64, 0u64);
    loop {
        let (a1, b1) = acc(d, x);
        let (a2, b2) = acc(d + 0.5 * h * dv, x + 0.5 * h * u);
        let (a3, b3) = acc(d + 0.5 * h * (dv + 0.5 * h * a1), x + 0.5 * h * (u + 0.5 * h * b1));
        let (a4, b4) = acc(d + h * (dv + 0.5 * h * a2), x + h * (u + 0.5 * h * b2));
        let nd = d + h * dv + h * h / 6.0 * (a1 + a2 + a3);
        let nx = x + h * u + h * h / 6.0 * (b1 + b2 + b3);
        dv += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        u += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        d = nd;
        x = nx;
        if d <= 0.0 {
            return (u / vt, sliding as f64 / steps as f64);
        }
        let fn_ = 4.0 / 3.0 * e_star * (r * d).sqrt() * d;
        let st = 8.0 * g_star * (r * d).sqrt();
        steps += 1;
        if st * x.abs() > mu * fn_ {
            x = x.signum() * mu * fn_ / st;
            sliding += 1;
        }
    }
}

#[test]
fn sticking_impact_when_tangential_follows_normal_reverses_contact_velocity() {
    // With S_t/m_t = (2/3) S_n/m (G*/E* = 1/21) the tangential spring tracks the overlap,
    // x = (v_t/v_n) δ, so the contact point's tangential velocity reverses exactly, J_t = 4/7 m v_t
    // and the rebound spin is ω = 10 v_t/(7 r). Tolerance 1 %.
    let e_star = 1.0e9;
    let law = law(e_star, e_star / 21.0, 1.0, 1.0, DampingModel::Exact);
    let (vn, vt) = (0.1, 0.05); // tan θ = 0.5 ≤ 7μ/2: sticks throughout
    let imp = wall_impact(law, vn, vt, 1000.0);
    let spin = 10.0 * vt / (7.0 * R);
    assert!(
        rel_err(imp.spin_y, spin) < 0.01,
        "spin {} vs Mindlin {}",
        imp.spin_y,
        spin
    );
    let u_out = imp.vx_out - R * imp.spin_y;
    assert!(
        rel_err(u_out, -vt) < 0.01,
        "contact-point velocity {} vs {}",
        u_out,
        -vt
    );
}

#[test]
fn sticking_impact_at_small_incidence_follows_mindlin() {
    // Glass on a rigid wall, μ = 0.3, elastic, at small incidence (tan θ = 0.2 μ): the contact
    // sticks for most of the impact (micro-slip only as F_n vanishes at the start and end, as in
    // Mindlin-Deresiewicz). With ν = 0.3 the tangential spring oscillates about twice as fast as
    // the normal one, so the contact-point velocity ends near +v_t rather than reversed; the
    // rebound contact-point velocity equals the reference within 1 % and the spin within 1 % of
    // the full-stick scale 10 v_t/(7r).
    let (es, gs) = rigid_wall_moduli(Glass::E, Glass::NU);
    let mu = 0.3;
    let m = Glass::RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let vn = 0.1;
    let vt = 0.2 * mu * vn;
    let (u_ratio, slide_fraction) = mindlin_reference(es, gs, m, R, vn, vt, mu);
    assert!(
        slide_fraction < 0.5,
        "reference should mostly stick, slid {slide_fraction}"
    );
    let imp = wall_impact(law(es, gs, 1.0, mu, DampingModel::Exact), vn, vt, 1000.0);
    let j_t = 2.0 * m / 7.0 * (vt - u_ratio * vt);
    let spin = R * j_t / (0.4 * m * R * R);
    let scale = 10.0 * vt / (7.0 * R);
    assert!(
        (imp.spin_y - spin).abs() < 0.01 * scale,
        "spin {} vs Mindlin {}",
        imp.spin_y,
        spin
    );
    let u_out = imp.vx_out - R * imp.spin_y;
    assert!(
        rel_err(u_out, u_ratio * vt) < 0.01,
        "contact-point velocity {} vs {}",
        u_out,
        u_ratio * vt
    );
    // Sticking, not sliding: the impulse ratio stays below μ.
    assert!(imp.impulse_t.abs() < mu * imp.impulse_n.abs());
}
