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
