//! Static plane walls. A wall is the limit R → ∞, m → ∞ of a sphere: R* = r, m* = m.

use super::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneWall {
    pub point: Vec3,
    /// Unit normal pointing to the side the particles are on.
    pub normal: Vec3,
    pub material: u16,
}

impl PlaneWall {
    /// Overlap of a sphere with the wall (positive when in contact).
    #[inline(always)]
    pub fn overlap(&self, x: &Vec3, r: f64) -> f64 {
        r - (x - self.point).dot(&self.normal)
    }
}

/// The six faces of the box [lo, hi] as walls of one material, normals pointing inside.
pub fn box_walls(lo: Vec3, hi: Vec3, material: u16) -> Vec<PlaneWall> {
    let mut walls = Vec::with_capacity(6);
    for axis in 0..3 {
        let mut n = Vec3::zeros();
        n[axis] = 1.0;
        walls.push(PlaneWall {
            point: lo,
            normal: n,
            material,
        });
        walls.push(PlaneWall {
            point: hi,
            normal: -n,
            material,
        });
    }
    walls
}
