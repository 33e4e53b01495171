//! `cargo bench`: the cost of one Hertz-Mindlin contact evaluation and of one DEM step of a
//! small dense bed. The peer comparison lives in `cfddem bench dem --liggghts` (BENCHMARKS.md).

use cfddem::dem::effective::{effective_modulus, effective_shear_modulus};
use cfddem::dem::hertz_mindlin::contact_force;
use cfddem::dem::{ContactLaw, ContactTable, DampingModel, DemWorld, PairProps, Particles, Vec3};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn law() -> ContactLaw {
    let (e, nu) = (5.0e6, 0.3);
    ContactLaw::from_moduli(
        effective_modulus(e, nu, e, nu),
        effective_shear_modulus(e, nu, e, nu),
        PairProps {
            restitution: 0.9,
            friction: 0.5,
            rolling_friction: 0.0,
        },
        DampingModel::Exact,
    )
}

fn kernel(c: &mut Criterion) {
    let law = law();
    let n = Vec3::new(0.0, 0.6, 0.8);
    let v = Vec3::new(0.01, -0.02, -0.05);
    c.bench_function("hertz_mindlin contact_force", |b| {
        let mut spring = Vec3::new(1e-7, 0.0, 0.0);
        b.iter(|| {
            contact_force(
                black_box(&law),
                black_box(2.5e-4),
                black_box(6.5e-7),
                black_box(1.0e-5),
                &n,
                &v,
                &mut spring,
                1.0e-5,
            )
        })
    });
}

fn bed_step(c: &mut Criterion) {
    // 2,000 spheres on a touching lattice in a box, settled for 2,000 steps, then timed per step.
    let mut p = Particles::default();
    let (nx, ny, nz, a) = (10usize, 10usize, 20usize, 1.0e-3);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let x = Vec3::new((i as f64 + 0.5) * a, (j as f64 + 0.5) * a, (k as f64 + 0.5) * a);
                p.push(x, Vec3::zeros(), Vec3::zeros(), 0.5e-3, 2500.0, 0);
            }
        }
    }
    let hi = Vec3::new(nx as f64 * a, ny as f64 * a, (nz + 2) as f64 * a);
    let walls = cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0);
    let mut w = DemWorld::new(
        p,
        walls,
        ContactTable::uniform(law()),
        Vec3::new(0.0, 0.0, -9.81),
        1.0e-5,
        Vec3::zeros(),
        hi,
        2.0e-4,
    );
    for _ in 0..2000 {
        w.step();
    }
    c.bench_function("dem step, 2000-sphere bed", |b| b.iter(|| w.step()));
}

criterion_group!(benches, kernel, bed_step);
criterion_main!(benches);
