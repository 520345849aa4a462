//! Polygons to triangles, for the importers whose faces may have more than
//! three corners (OBJ, PLY).
//!
//! A fan from the first corner is right only for convex polygons: on a
//! concave one (an L, a star, a letter outline) some fan triangles fold
//! over the outside. [`Triangulator`] clips ears instead, on the polygon's
//! best-fit plane: the plane whose normal is Newell's (the sum of the
//! edges' cross terms, exact for a planar polygon and the least-squares
//! choice for a non-planar one), so a slightly bent quad from a modeller
//! still triangulates as its outline looks from that normal. The triangles
//! keep the polygon's winding: their normals point the way Newell's does.
//!
//! Triangles and convex quads (nearly every face of a real file) take a
//! short path; a polygon whose outline crosses itself, for which no ear
//! exists, has its remainder fanned (as other importers do).

use glam::{DVec2, DVec3, Vec3};

/// Triangulates polygons, keeping its scratch space between calls so that
/// a file of a million quads allocates nothing per face.
#[derive(Debug, Default)]
pub struct Triangulator {
    /// Each corner's next and previous corner among those not yet clipped.
    next: Vec<usize>,
    prev: Vec<usize>,
    /// Whether each corner is reflex (among the corners not yet clipped).
    is_reflex: Vec<bool>,
    /// The reflex corners by grid cell: cell `i`'s are
    /// `cell_items[cell_start[i]..cell_start[i + 1]]`.
    cell_start: Vec<usize>,
    cell_items: Vec<usize>,
    /// The corners projected onto the best-fit plane.
    projected: Vec<DVec2>,
}

impl Triangulator {
    /// A triangulator with empty scratch space.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends to `out` the `polygon.len() - 2` triangles of the polygon
    /// whose corners are `polygon` (indices into `positions`, in order);
    /// nothing for fewer than three corners. Indices must be in range.
    pub fn triangulate(&mut self, positions: &[Vec3], polygon: &[u32], out: &mut Vec<[u32; 3]>) {
        let n = polygon.len();
        if n < 3 {
            return;
        }
        if n == 3 {
            out.push([polygon[0], polygon[1], polygon[2]]);
            return;
        }
        let p = |i: usize| positions[polygon[i] as usize].as_dvec3();

        // Newell's normal, around the centroid for precision far from the origin
        let centre = (0..n).map(p).sum::<DVec3>() / n as f64;
        let mut normal = DVec3::ZERO;
        for i in 0..n {
            let (a, b) = (p(i) - centre, p((i + 1) % n) - centre);
            normal += a.cross(b);
        }
        if normal.length_squared() <= 0.0 || !normal.is_finite() {
            // Collinear or broken corners: any triangles are degenerate and
            // dropped by validation; a fan keeps the count right
            fan(polygon, out);
            return;
        }
        let normal = normal.normalize();
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        self.projected.clear();
        self.projected.extend((0..n).map(|i| {
            let q = p(i) - centre;
            DVec2::new(q.dot(u), q.dot(v))
        }));
        let pr = &self.projected;
        // In the plane (u, v) with u x v = normal, the outline runs counter-clockwise
        let turn = |a: usize, b: usize, c: usize| (pr[b] - pr[a]).perp_dot(pr[c] - pr[b]);

        // A convex quad: split along the shorter diagonal's valid side
        if n == 4 {
            let convex = (0..4).all(|i| turn(i, (i + 1) % 4, (i + 2) % 4) > 0.0);
            if convex {
                // Either diagonal works; the shorter one gives better triangles
                let d02 = (pr[2] - pr[0]).length_squared();
                let d13 = (pr[3] - pr[1]).length_squared();
                if d02 <= d13 {
                    out.extend([[polygon[0], polygon[1], polygon[2]], [polygon[0], polygon[2], polygon[3]]]);
                } else {
                    out.extend([[polygon[1], polygon[2], polygon[3]], [polygon[1], polygon[3], polygon[0]]]);
                }
                return;
            }
        }

        // Clip ears: a convex corner whose triangle holds no reflex corner
        // (only a reflex corner can lie inside an ear of a simple polygon).
        // The corners left form a ring of next/previous links, and the
        // reflex ones are bucketed by a grid over the outline's bounds, so
        // that an ear is tested against the reflex corners near it only: a
        // polygon of many corners (a fine circle rounds to half reflex
        // corners) costs about n sqrt(r), not n r
        self.next.clear();
        self.next.extend((0..n).map(|i| (i + 1) % n));
        self.prev.clear();
        self.prev.extend((0..n).map(|i| (i + n - 1) % n));
        self.is_reflex.clear();
        self.is_reflex.extend((0..n).map(|i| turn((i + n - 1) % n, i, (i + 1) % n) <= 0.0));
        let grid = ReflexGrid::new(pr, &self.is_reflex, &mut self.cell_start, &mut self.cell_items);
        let (next, prev, is_reflex) = (&mut self.next, &mut self.prev, &mut self.is_reflex);
        let mut left = n;
        let mut b = 0;
        let mut since_clip = 0;
        while left > 3 {
            let (a, c) = (prev[b], next[b]);
            let is_ear = turn(a, b, c) > 0.0
                && grid
                    .near(pr[a], pr[b], pr[c])
                    .all(|k| !is_reflex[k] || k == a || k == c || !inside(pr[k], pr[a], pr[b], pr[c]));
            if is_ear {
                out.push([polygon[a], polygon[b], polygon[c]]);
                next[a] = c;
                prev[c] = a;
                left -= 1;
                since_clip = 0;
                // A neighbour may have turned convex (never the other way)
                for k in [a, c] {
                    if is_reflex[k] && turn(prev[k], k, next[k]) > 0.0 {
                        is_reflex[k] = false;
                    }
                }
                b = c;
            } else {
                since_clip += 1;
                b = next[b];
                if since_clip > left {
                    // No ear left (the outline crosses itself): fan the rest
                    let mut rest = Vec::with_capacity(left);
                    let mut k = b;
                    for _ in 0..left {
                        rest.push(polygon[k]);
                        k = next[k];
                    }
                    fan(&rest, out);
                    return;
                }
            }
        }
        out.push([polygon[prev[b]], polygon[b], polygon[next[b]]]);
    }
}

/// The reflex corners of a polygon bucketed by a uniform grid of about
/// one cell per reflex corner over the projected corners' bounds.
struct ReflexGrid<'a> {
    lo: DVec2,
    /// Cells per unit of the projection, along each axis.
    scale: DVec2,
    /// Cells along each axis.
    cells: usize,
    start: &'a [usize],
    items: &'a [usize],
}

impl<'a> ReflexGrid<'a> {
    /// Buckets the corners of `projected` marked in `is_reflex`, in the
    /// scratch arrays `start` and `items`.
    fn new(projected: &[DVec2], is_reflex: &[bool], start: &'a mut Vec<usize>, items: &'a mut Vec<usize>) -> Self {
        let reflex = is_reflex.iter().filter(|&&r| r).count();
        let lo = projected.iter().fold(DVec2::INFINITY, |a, &p| a.min(p));
        let hi = projected.iter().fold(DVec2::NEG_INFINITY, |a, &p| a.max(p));
        // sqrt(r) cells a side, at most 1024
        #[expect(clippy::cast_possible_truncation, reason = "clamped to 1..=1024")]
        let cells = (reflex as f64).sqrt().ceil().clamp(1.0, 1024.0) as usize;
        let extent = (hi - lo).max(DVec2::splat(1e-300));
        let scale = DVec2::splat(cells as f64) / extent;
        let mut grid = ReflexGrid { lo, scale, cells, start: &[], items: &[] };
        // Count the corners per cell, then place them
        start.clear();
        start.resize(cells * cells + 1, 0);
        for (k, _) in is_reflex.iter().enumerate().filter(|(_, &r)| r) {
            start[grid.cell(projected[k]) + 1] += 1;
        }
        for i in 0..cells * cells {
            start[i + 1] += start[i];
        }
        items.clear();
        items.resize(reflex, 0);
        let mut fill = start.clone();
        for (k, _) in is_reflex.iter().enumerate().filter(|(_, &r)| r) {
            let cell = grid.cell(projected[k]);
            items[fill[cell]] = k;
            fill[cell] += 1;
        }
        grid.start = start;
        grid.items = items;
        grid
    }

    /// The cell column or row of a coordinate already scaled.
    fn axis(&self, x: f64) -> usize {
        // Truncation is the floor here: x >= 0 after the clamp
        #[expect(clippy::cast_possible_truncation, reason = "clamped to the grid")]
        let i = x.clamp(0.0, (self.cells - 1) as f64) as usize;
        i
    }

    /// The cell of point `p`.
    fn cell(&self, p: DVec2) -> usize {
        let q = (p - self.lo) * self.scale;
        self.axis(q.y) * self.cells + self.axis(q.x)
    }

    /// The reflex corners (some of them clipped or no longer reflex since)
    /// in the cells the triangle `a b c` overlaps.
    fn near(&self, a: DVec2, b: DVec2, c: DVec2) -> impl Iterator<Item = usize> + '_ {
        let q = |p: DVec2| (p - self.lo) * self.scale;
        let (lo, hi) = (q(a).min(q(b)).min(q(c)), q(a).max(q(b)).max(q(c)));
        let (x0, x1, y0, y1) = (self.axis(lo.x), self.axis(hi.x), self.axis(lo.y), self.axis(hi.y));
        (y0..=y1).flat_map(move |y| {
            let row = y * self.cells;
            self.items[self.start[row + x0]..self.start[row + x1 + 1]].iter().copied()
        })
    }
}

/// A fan from the first corner.
fn fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 2..polygon.len() {
        out.push([polygon[0], polygon[i - 1], polygon[i]]);
    }
}

/// Whether `p` lies in the counter-clockwise triangle `a b c` or on its
/// boundary (a corner on an ear's edge blocks it: clipping that ear would
/// leave a polygon touching itself).
fn inside(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    (b - a).perp_dot(p - a) >= 0.0 && (c - b).perp_dot(p - b) >= 0.0 && (a - c).perp_dot(p - c) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The triangles of a polygon given by its corners.
    fn triangles(corners: &[Vec3]) -> Vec<[u32; 3]> {
        let polygon: Vec<u32> = (0..u32::try_from(corners.len()).unwrap()).collect();
        let mut out = Vec::new();
        Triangulator::new().triangulate(corners, &polygon, &mut out);
        out
    }

    /// The summed area of the triangles, each signed along `normal`.
    fn signed_area(corners: &[Vec3], tris: &[[u32; 3]], normal: Vec3) -> f32 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| corners[i as usize]);
                0.5 * (b - a).cross(c - a).dot(normal)
            })
            .sum()
    }

    #[test]
    fn concave_l_is_not_folded() {
        // An L of area 3, counter-clockwise seen from +z, its reflex corner at (1, 1)
        let l: Vec<Vec3> = [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]
            .iter()
            .map(|&(x, y)| Vec3::new(x, y, 0.0))
            .collect();
        // Start the polygon at each corner: a fan from (2, 1) or (1, 2) would fold
        for start in 0..l.len() {
            let rotated: Vec<Vec3> = (0..l.len()).map(|i| l[(start + i) % l.len()]).collect();
            let tris = triangles(&rotated);
            assert_eq!(tris.len(), 4);
            // Every triangle faces +z, and together they cover the area once
            for t in &tris {
                assert!(signed_area(&rotated, &[*t], Vec3::Z) > 0.0, "start {start}: {t:?} folds over");
            }
            assert!((signed_area(&rotated, &tris, Vec3::Z) - 3.0).abs() < 1e-5);
        }
    }

    #[test]
    fn star_and_winding() {
        // A five-pointed star, clockwise seen from +z (so counter-clockwise from -z)
        let star: Vec<Vec3> = (0..10)
            .map(|i| {
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                let a = -(i as f32) * std::f32::consts::TAU / 10.0;
                Vec3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect();
        let tris = triangles(&star);
        assert_eq!(tris.len(), 8);
        for t in &tris {
            assert!(signed_area(&star, &[*t], -Vec3::Z) > 0.0, "{t:?} folds over or flips the winding");
        }
    }

    #[test]
    fn non_planar_quad_and_far_from_origin() {
        // A quad bent out of its plane, far from the origin, tilted
        let base = Vec3::new(1.0e5, -2.0e5, 3.0e4);
        let q = [Vec3::new(0., 0., 0.), Vec3::new(1., 0., 0.1), Vec3::new(1., 1., 0.), Vec3::new(0., 1., 0.1)]
            .map(|c| base + c);
        let tris = triangles(&q);
        assert_eq!(tris.len(), 2);
        for t in &tris {
            assert!(signed_area(&q, &[*t], Vec3::Z) > 0.0);
        }
        // A concave (dart) quad splits through its reflex corner
        let dart = [Vec3::new(0., 0., 0.), Vec3::new(2., 1., 0.), Vec3::new(0., 2., 0.), Vec3::new(0.5, 1., 0.)];
        let tris = triangles(&dart);
        assert!(tris.iter().all(|t| t.contains(&3)), "{tris:?}");
        assert!(tris.iter().all(|t| signed_area(&dart, &[*t], Vec3::Z) > 0.0));
    }

    #[test]
    fn degenerate_and_self_crossing_keep_the_count() {
        let line = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::X * 3.0];
        assert_eq!(triangles(&line).len(), 2);
        // A bow tie crosses itself: no ear test can be trusted, but n - 2 triangles come out
        let bow = [Vec3::new(0., 0., 0.), Vec3::new(1., 1., 0.), Vec3::new(1., 0., 0.), Vec3::new(0., 1., 0.)];
        assert_eq!(triangles(&bow).len(), 2);
        let zigzag: Vec<Vec3> = (0..9).map(|i| Vec3::new(i as f32, if i % 2 == 0 { 0.0 } else { 1.0 }, 0.0)).collect();
        assert_eq!(triangles(&zigzag).len(), 7);
    }

    #[test]
    fn a_fine_circle_is_quick() {
        // 100,000 corners on a circle: after rounding, about half count as reflex
        let n = 100_000;
        let circle: Vec<Vec3> = (0..n)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / n as f32;
                Vec3::new(1000.0 * a.cos(), 1000.0 * a.sin(), 0.0)
            })
            .collect();
        let start = std::time::Instant::now();
        let tris = triangles(&circle);
        assert_eq!(tris.len(), n - 2);
        // A generous bound: about two seconds in a release build on two cores, 21 s with a linear scan
        assert!(start.elapsed().as_secs_f64() < 20.0, "{:?}", start.elapsed());
        let area = signed_area(&circle, &tris, Vec3::Z);
        let exact = std::f32::consts::PI * 1000.0 * 1000.0;
        assert!((area - exact).abs() < 1e-3 * exact, "{area} against {exact}");
    }

    #[test]
    fn a_comb_of_many_corners_covers_its_area_once() {
        // A comb: a base with 2000 teeth, 8000 corners, half of them reflex
        let teeth = 2000;
        let mut comb = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0 * teeth as f32, 0.0, 0.0)];
        for k in (0..teeth).rev() {
            let x = 2.0 * k as f32;
            comb.extend([Vec3::new(x + 2.0, 1.0, 0.0), Vec3::new(x + 1.5, 3.0, 0.0), Vec3::new(x + 1.0, 1.0, 0.0)]);
            comb.push(Vec3::new(x + 0.5, 1.0, 0.0));
        }
        comb.pop();
        comb.push(Vec3::new(0.0, 1.0, 0.0));
        let tris = triangles(&comb);
        assert_eq!(tris.len(), comb.len() - 2);
        assert!(tris.iter().all(|t| signed_area(&comb, &[*t], Vec3::Z) > 0.0));
        // The base (2 teeth wide per tooth, 1 high) plus a triangle of area 1 per tooth, less the gaps
        let area = signed_area(&comb, &tris, Vec3::Z);
        let outline: f32 = (0..comb.len())
            .map(|i| {
                let (a, b) = (comb[i], comb[(i + 1) % comb.len()]);
                0.5 * (a.x * b.y - b.x * a.y)
            })
            .sum();
        assert!((area - outline).abs() < 1e-2 * outline, "{area} against {outline}");
    }
}
