//! Static plane walls and their contact law. A wall is the limit R → ∞, m → ∞ of a sphere:
//! R* = r, m* = m, and it does not move.

use super::hertz_mindlin::contact_force;
use super::{ContactTable, Vec3};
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

    /// The Hertz-Mindlin contact of a sphere of material `material` (centre `x`, radius `r`,
    /// mass `m`, velocity `v`, spin `w`) with the wall, or None when apart. `spring` is the
    /// (sphere, wall) Mindlin spring, updated; apart, it is reset. (The values come by copy:
    /// the sweep keeps them in registers.)
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn contact(
        &self,
        laws: &ContactTable,
        material: u16,
        x: Vec3,
        r: f64,
        m: f64,
        v: Vec3,
        w: Vec3,
        spring: &mut Vec3,
        dt: f64,
    ) -> Option<WallContact> {
        let delta = self.overlap(&x, r);
        if delta <= 0.0 {
            *spring = Vec3::zeros();
            return None;
        }
        let n = self.normal;
        let v_rel = v - (w * r).cross(&n);
        let law = laws.get(material, self.material);
        let cf = contact_force(law, r, m, delta, &n, &v_rel, spring, dt);
        Some(WallContact {
            force: n * cf.normal + cf.tangential,
            moment: n.cross(&cf.tangential) * r,
            overlap: delta,
        })
    }
}

/// A sphere's contact with a wall: the force on the sphere, n × F_t r (the torque on the
/// sphere is minus it), and the overlap δ > 0.
#[derive(Clone, Copy, Debug)]
pub struct WallContact {
    pub force: Vec3,
    pub moment: Vec3,
    pub overlap: f64,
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
