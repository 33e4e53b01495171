//! A uniform grid over the domain box for finding nearby spheres while placing and checking.
//!
//! Cells are at least as wide as the largest diameter, so every sphere that can touch a sphere in
//! cell c has its centre in c or one of its 26 neighbours. Cells hold intrusive linked lists
//! (`head`/`next`), so inserting is O(1) and the grid never reallocates per cell.

use super::model::Vec3;

const EMPTY: u32 = u32::MAX;
const MAX_CELLS: usize = 1 << 26;

pub struct Grid {
    min: Vec3,
    inv_h: f64,
    dims: [usize; 3],
    head: Vec<u32>,
    next: Vec<u32>,
}

impl Grid {
    /// A grid over `[min, max]` with cells ≥ `cell_min`, sized for about `expected` spheres
    /// (cells are widened if needed to keep their number ≲ 8 × expected).
    pub fn new(min: Vec3, max: Vec3, cell_min: f64, expected: usize) -> Grid {
        let size = max - min;
        let max_cells = expected.saturating_mul(8).clamp(4096, MAX_CELLS) as f64;
        let by_count = (size.x * size.y * size.z / max_cells).cbrt();
        let mut h = cell_min.max(by_count);
        if !(h.is_finite() && h > 0.0) {
            h = size.max().max(f64::MIN_POSITIVE);
        }
        // Flat boxes can still round up to too many cells: widen until they fit.
        let dims = loop {
            let dim = |l: f64| ((l / h).ceil().max(1.0)).min(MAX_CELLS as f64) as usize;
            let dims = [dim(size.x), dim(size.y), dim(size.z)];
            if dims
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .is_some_and(|n| n <= MAX_CELLS)
            {
                break dims;
            }
            h *= 2.0;
        };
        Grid {
            min,
            inv_h: 1.0 / h,
            dims,
            head: vec![EMPTY; dims[0] * dims[1] * dims[2]],
            next: Vec::with_capacity(expected),
        }
    }

    fn coord(&self, p: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for (axis, c) in c.iter_mut().enumerate() {
            let f = ((p[axis] - self.min[axis]) * self.inv_h).floor();
            // Clamped: particles exactly on (or rounding past) the far face stay in the last cell.
            *c = if f > 0.0 {
                (f as usize).min(self.dims[axis] - 1)
            } else {
                0
            };
        }
        c
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Inserts sphere `id`; ids must be inserted as 0, 1, 2, ... (the `ParticleSet` order).
    pub fn insert(&mut self, id: usize, p: &Vec3) {
        debug_assert_eq!(id, self.next.len());
        let cell = self.index(self.coord(p));
        self.next.push(self.head[cell]);
        self.head[cell] = id as u32;
    }

    /// Calls `f` for every sphere in the 3×3×3 cells around `p` until it returns `true`;
    /// returns whether it did.
    pub fn any_near(&self, p: &Vec3, mut f: impl FnMut(usize) -> bool) -> bool {
        let c = self.coord(p);
        let range = |axis: usize| c[axis].saturating_sub(1)..=(c[axis] + 1).min(self.dims[axis] - 1);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let mut id = self.head[self.index([x, y, z])];
                    while id != EMPTY {
                        if f(id as usize) {
                            return true;
                        }
                        id = self.next[id as usize];
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_neighbours_across_cells_and_not_far_ones() {
        let mut g = Grid::new(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0), 0.1, 10);
        let pts = [
            Vec3::new(0.05, 0.05, 0.05),
            Vec3::new(0.14, 0.05, 0.05),
            Vec3::new(0.9, 0.9, 0.9),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        for (i, p) in pts.iter().enumerate() {
            g.insert(i, p);
        }
        let mut near = Vec::new();
        g.any_near(&pts[0], |j| {
            near.push(j);
            false
        });
        near.sort();
        assert_eq!(near, vec![0, 1]);
        let mut far = Vec::new();
        g.any_near(&Vec3::new(0.99, 0.99, 0.99), |j| {
            far.push(j);
            false
        });
        far.sort();
        assert_eq!(far, vec![2, 3]);
    }

    #[test]
    fn huge_boxes_with_tiny_cells_stay_bounded() {
        let g = Grid::new(Vec3::zeros(), Vec3::new(1e3, 1e3, 1e-3), 1e-9, 10);
        assert!(g.head.len() <= 1 << 26);
    }
}
