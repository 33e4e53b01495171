//! Struct-of-arrays particle storage: each hot loop touches only the arrays it needs.

use super::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    pub position: Vec<Vec3>,
    pub velocity: Vec<Vec3>,
    /// Angular velocity, rad/s.
    pub spin: Vec<Vec3>,
    /// Total force of the last force evaluation (contacts + gravity + external).
    pub force: Vec<Vec3>,
    pub torque: Vec<Vec3>,
    /// Velocity and spin predicted at the end of the step (v + ½Δt a after the first kick): what
    /// the velocity-dependent contact forces use, which makes damping second-order in Δt.
    pub velocity_predicted: Vec<Vec3>,
    pub spin_predicted: Vec<Vec3>,
    /// Set by the coupling before each step; kept until changed.
    pub external_force: Vec<Vec3>,
    pub external_torque: Vec<Vec3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1/I with I = m d²/10 = 2/5 m r² (solid sphere).
    pub inv_inertia: Vec<f64>,
    pub material: Vec<u16>,
    /// Each particle's number for life, given in insertion order (`next_id` is the next one):
    /// indices change when particles leave or are put in spatial order (`spatial_order`), ids
    /// do not, so outputs and anyone following a particle use them.
    pub id: Vec<u32>,
    pub next_id: u32,
}

impl Particles {
    pub(crate) fn memory(&self, r: &mut crate::dem::MemoryReport) {
        use crate::dem::memory::bytes;
        let vectors = [
            &self.position,
            &self.velocity,
            &self.spin,
            &self.force,
            &self.torque,
            &self.velocity_predicted,
            &self.spin_predicted,
            &self.external_force,
            &self.external_torque,
        ];
        let scalars = [&self.radius, &self.mass, &self.inv_mass, &self.inv_inertia];
        r.add(
            "particles",
            vectors.iter().map(|v| bytes(v)).sum::<usize>()
                + scalars.iter().map(|v| bytes(v)).sum::<usize>()
                + bytes(&self.material)
                + bytes(&self.id),
        );
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    pub fn push(&mut self, position: Vec3, velocity: Vec3, spin: Vec3, radius: f64, density: f64, material: u16) {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let inertia = 0.4 * mass * radius * radius;
        self.position.push(position);
        self.velocity.push(velocity);
        self.spin.push(spin);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.velocity_predicted.push(velocity);
        self.spin_predicted.push(spin);
        self.external_force.push(Vec3::zeros());
        self.external_torque.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(material);
        self.id.push(self.next_id);
        // A run inserting more than 4.29e9 particles over its life wraps the numbering; ids
        // then repeat (the physics does not read them).
        self.next_id = self.next_id.wrapping_add(1);
    }

    /// Keeps the particles with `keep[i]` (every array alike), in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn cut<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        assert_eq!(keep.len(), self.len());
        cut(&mut self.position, keep);
        cut(&mut self.velocity, keep);
        cut(&mut self.spin, keep);
        cut(&mut self.force, keep);
        cut(&mut self.torque, keep);
        cut(&mut self.velocity_predicted, keep);
        cut(&mut self.spin_predicted, keep);
        cut(&mut self.external_force, keep);
        cut(&mut self.external_torque, keep);
        cut(&mut self.radius, keep);
        cut(&mut self.mass, keep);
        cut(&mut self.inv_mass, keep);
        cut(&mut self.inv_inertia, keep);
        cut(&mut self.material, keep);
        cut(&mut self.id, keep);
    }

    /// Puts the particles in the order `order` (`order[new] = old`, a permutation), every
    /// array alike.
    pub fn permute(&mut self, order: &[u32]) {
        fn pick<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32]) {
            *v = super::huge_pages::gather(v, order);
        }
        assert_eq!(order.len(), self.len());
        pick(&mut self.position, order);
        pick(&mut self.velocity, order);
        pick(&mut self.spin, order);
        pick(&mut self.force, order);
        pick(&mut self.torque, order);
        pick(&mut self.velocity_predicted, order);
        pick(&mut self.spin_predicted, order);
        pick(&mut self.external_force, order);
        pick(&mut self.external_torque, order);
        pick(&mut self.radius, order);
        pick(&mut self.mass, order);
        pick(&mut self.inv_mass, order);
        pick(&mut self.inv_inertia, order);
        pick(&mut self.material, order);
        pick(&mut self.id, order);
    }

    /// Numbers the particles 0, 1, … in index order if they carry no ids (made as plain
    /// arrays, not by `push`).
    pub fn ensure_ids(&mut self) {
        if self.id.len() != self.len() {
            self.id = (0..self.len() as u32).collect();
            self.next_id = self.len() as u32;
        }
    }

    pub fn volume(&self, i: usize) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radius[i].powi(3)
    }

    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
}
