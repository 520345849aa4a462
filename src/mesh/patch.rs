//! Bicubic Bézier patches, tessellated at load into the mesh path: a grid
//! of triangles fine enough to stay within a stated distance (the
//! *flatness*) of the exact surface, with each vertex's normal taken from
//! the exact surface, so the shading is that of the patch, not of its
//! facets.
//!
//! # A patch
//! Sixteen control points in rows of four: point `4 r + c` is `P[r][c]`,
//! and the surface is `S(u, v) = sum B_c(u) B_r(v) P[r][c]` over the cubic
//! Bernstein polynomials `B`, `u` running along a row and `v` down the
//! rows, both in `[0, 1]`. The front of the patch is the side `dS/du x
//! dS/dv` faces; the triangles wind counter-clockwise seen from it, as the
//! mesh path expects. With this convention Newell's teapot faces outward.
//!
//! # How fine
//! The grid is uniform, `n x n` cells of two triangles each, with one `n`
//! for every patch of an object. Over a cell of sides `h = 1 / n`, the
//! linear interpolant of `S` at the cell's corners differs from `S` by at
//! most `(h^2 / 8) (M_uu + 2 M_uv + M_vv)` (Filip, Magedson and Markot,
//! *Surface algorithms using bounds on derivatives*, CAGD 1986), where
//! `M_xy` bounds the second partial derivatives over the patch. For a
//! Bézier patch those bounds come from the control points: `|S_uu| <= 6
//! max |P[r][c+2] - 2 P[r][c+1] + P[r][c]|`, `|S_vv|` likewise down the
//! columns, and `|S_uv| <= 9 max |P[r+1][c+1] - P[r+1][c] - P[r][c+1] +
//! P[r][c]|` (the derivatives of a Bézier patch are Bézier patches of the
//! differences, inside their control points' hull). Each patch needs the
//! smallest `n` that brings its bound under the flatness
//! ([`BezierPatch::steps_for`]); the object takes the largest. That bound
//! is on the distance between `S(u, v)` and the triangle's point of the
//! same parameters, so it bounds the distance from every point of the
//! tessellation to the surface (and back) too.
//!
//! # Watertight seams
//! Patches that share an edge (the same four control points, in either
//! order) must give bitwise the same vertices along it, or rays slip
//! between them. A uniform `n` puts the vertices at the same parameters,
//! and every boundary vertex is evaluated from the edge's own four points
//! as a cubic curve, in the one direction both patches agree on (the
//! lexicographically smaller order of the four points), so both patches
//! compute the same f64 value by the same operations and round it to the
//! same f32. The mesh path's triangle test is watertight across edges
//! whose endpoints are bitwise equal, so no ray passes between two
//! patches. Triangles that a collapsed edge (a patch pinched to a point,
//! as the teapot's lid and bottom are) reduces to a segment are left out.
//!
//! # Normals
//! Each vertex's normal is `dS/du x dS/dv` at its parameters, in f64. Where
//! that vanishes (a collapsed edge), the normal is taken a hair inside the
//! patch, at parameters moved by `1e-4` towards its centre, where it is the
//! limit's direction to within that. A patch's vertices are its own (not
//! shared with its neighbours), so a crease between patches stays sharp.
//!
//! # The patch file
//! Newell's indexed form (`.patches`, plain text; blank lines and text
//! after `#` are ignored): the number of patches; one line per patch of 16
//! control-point indices, counted from 1, separated by commas or spaces
//! (four rows of four, as above); the number of points; one line per
//! point, `x, y, z`.

use std::path::Path;

use glam::{DVec3, Vec2, Vec3};

use super::{Mesh, MeshError};

/// The default flatness of a scene's patches, as a fraction of their
/// control points' extent (the diagonal of their box): half a pixel for an
/// object a thousand pixels across.
pub const DEFAULT_FLATNESS: f64 = 5e-4;

/// The most grid steps along each side of a patch.
pub const MAX_STEPS: u32 = 1024;

/// The most triangles a tessellation may make.
pub const MAX_TRIANGLES: usize = 20_000_000;

/// One bicubic Bézier patch: 16 control points, rows of four (see the
/// module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BezierPatch {
    /// The control points, `points[4 r + c] = P[r][c]`.
    pub points: [DVec3; 16],
}

/// The four cubic Bernstein polynomials at `t`.
fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t]
}

/// Their derivatives at `t`.
fn bernstein_derivative(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t]
}

/// The point at `t` of the cubic Bézier curve with control points `p`.
pub fn curve_point(p: &[DVec3; 4], t: f64) -> DVec3 {
    let b = bernstein(t);
    p[0] * b[0] + p[1] * b[1] + p[2] * b[2] + p[3] * b[3]
}

/// The four points in the order both patches sharing the edge agree on:
/// as given, or reversed, whichever is lexicographically smaller (by x,
/// then y, then z of each point in turn); and whether that reversed them.
fn canonical_edge(p: [DVec3; 4]) -> ([DVec3; 4], bool) {
    let reversed = [p[3], p[2], p[1], p[0]];
    let (forward_key, reversed_key) = (p.map(|x| x.to_array()), reversed.map(|x| x.to_array()));
    let first_difference = forward_key.iter().flatten().zip(reversed_key.iter().flatten()).find(|(a, b)| a != b);
    match first_difference {
        Some((a, b)) if b < a => (reversed, true),
        _ => (p, false),
    }
}

impl BezierPatch {
    /// `P[r][c]`.
    fn at(&self, r: usize, c: usize) -> DVec3 {
        self.points[4 * r + c]
    }

    /// The surface point and its two partial derivatives at `(u, v)`.
    pub fn eval(&self, u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
        let (bu, bv) = (bernstein(u), bernstein(v));
        let (du, dv) = (bernstein_derivative(u), bernstein_derivative(v));
        let mut s = DVec3::ZERO;
        let mut s_u = DVec3::ZERO;
        let mut s_v = DVec3::ZERO;
        for r in 0..4 {
            for c in 0..4 {
                let p = self.at(r, c);
                s += p * (bu[c] * bv[r]);
                s_u += p * (du[c] * bv[r]);
                s_v += p * (bu[c] * dv[r]);
            }
        }
        (s, s_u, s_v)
    }

    /// The front-facing unit normal at `(u, v)` (see the module doc for
    /// collapsed edges); `None` where the patch has no normal at all.
    pub fn normal(&self, u: f64, v: f64) -> Option<DVec3> {
        let scale = self.extent();
        let tiny = 1e-12 * scale * scale;
        let (_, s_u, s_v) = self.eval(u, v);
        let n = s_u.cross(s_v);
        if n.length() > tiny {
            return Some(n.normalize());
        }
        // Step a hair inside, where a collapsed edge has opened
        let (u, v) = (u + (0.5 - u) * 1e-4, v + (0.5 - v) * 1e-4);
        let (_, s_u, s_v) = self.eval(u, v);
        let n = s_u.cross(s_v);
        (n.length() > tiny * 1e-8).then(|| n.normalize())
    }

    /// The diagonal of the control points' box.
    pub fn extent(&self) -> f64 {
        let lo = self.points.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
        let hi = self.points.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
        (hi - lo).length()
    }

    /// Bounds on `|S_uu|`, `|S_uv|` and `|S_vv|` over the patch, from the
    /// control points' differences (see the module doc).
    pub fn second_derivative_bounds(&self) -> (f64, f64, f64) {
        let mut m_uu = 0.0f64;
        let mut m_vv = 0.0f64;
        let mut m_uv = 0.0f64;
        for i in 0..4 {
            for k in 0..2 {
                m_uu = m_uu.max((self.at(i, k + 2) - 2.0 * self.at(i, k + 1) + self.at(i, k)).length());
                m_vv = m_vv.max((self.at(k + 2, i) - 2.0 * self.at(k + 1, i) + self.at(k, i)).length());
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                let twist = self.at(r + 1, c + 1) - self.at(r + 1, c) - self.at(r, c + 1) + self.at(r, c);
                m_uv = m_uv.max(twist.length());
            }
        }
        (6.0 * m_uu, 9.0 * m_uv, 6.0 * m_vv)
    }

    /// The fewest grid steps per side that keep the tessellation within
    /// `flatness` of the surface, at most [`MAX_STEPS`].
    pub fn steps_for(&self, flatness: f64) -> u32 {
        let (m_uu, m_uv, m_vv) = self.second_derivative_bounds();
        let need = ((m_uu + 2.0 * m_uv + m_vv) / (8.0 * flatness)).sqrt().ceil();
        if need.is_finite() && need < f64::from(MAX_STEPS) {
            #[expect(clippy::cast_possible_truncation, reason = "need is a whole number in [0, MAX_STEPS)")]
            let n = need as u32;
            n.max(1)
        } else {
            MAX_STEPS
        }
    }

    /// The grid point `(i, j)` of `n` steps, `u = i / n`, `v = j / n`:
    /// boundary points from their edge curve (see the module doc), the
    /// others from the surface.
    fn grid_point(&self, i: u32, j: u32, n: u32) -> DVec3 {
        let t = |k: u32| f64::from(k) / f64::from(n);
        let edge = |p: [DVec3; 4], k: u32| {
            let (q, reversed) = canonical_edge(p);
            curve_point(&q, if reversed { t(n - k) } else { t(k) })
        };
        let row = |r: usize| [self.at(r, 0), self.at(r, 1), self.at(r, 2), self.at(r, 3)];
        let column = |c: usize| [self.at(0, c), self.at(1, c), self.at(2, c), self.at(3, c)];
        if j == 0 {
            edge(row(0), i)
        } else if j == n {
            edge(row(3), i)
        } else if i == 0 {
            edge(column(0), j)
        } else if i == n {
            edge(column(3), j)
        } else {
            self.eval(t(i), t(j)).0
        }
    }
}

/// A tessellation and the grid it used.
#[derive(Debug, Clone)]
pub struct Tessellation {
    /// The triangles, with one normal per vertex from the exact surface.
    pub mesh: Mesh,
    /// The grid steps per side of every patch.
    pub steps: u32,
}

/// Tessellates `patches` to within `flatness` of their surface (see the
/// module doc): the mesh, or why not (a finer grid than [`MAX_STEPS`] or
/// more than [`MAX_TRIANGLES`] would be needed; a patch without a normal
/// anywhere).
pub fn tessellate(patches: &[BezierPatch], flatness: f64) -> Result<Tessellation, String> {
    let steps = patches.iter().map(|p| p.steps_for(flatness)).max().unwrap_or(1);
    let per_patch = 2 * (steps as usize) * (steps as usize);
    if patches.len().saturating_mul(per_patch) > MAX_TRIANGLES {
        return Err(format!(
            "{} patches at flatness {flatness} need {steps} x {steps} grids, more than {MAX_TRIANGLES} triangles: \
             raise `flatness`",
            patches.len()
        ));
    }
    let mut mesh = Mesh::default();
    for (k, patch) in patches.iter().enumerate() {
        let base = u32::try_from(mesh.positions.len()).map_err(|_| "too many vertices".to_owned())?;
        // The grid's points and normals, row by row (j the v index)
        let mut any_normal = false;
        for j in 0..=steps {
            for i in 0..=steps {
                mesh.positions.push(patch.grid_point(i, j, steps).as_vec3());
                let t = |k: u32| f64::from(k) / f64::from(steps);
                let n = patch.normal(t(i), t(j));
                any_normal |= n.is_some();
                mesh.normals.push(n.map_or(Vec3::Y, |n| n.as_vec3()));
                // The patch's own parameters are its texture coordinates
                #[expect(clippy::cast_possible_truncation, reason = "parameters in [0, 1]")]
                mesh.uvs.push(Vec2::new(t(i) as f32, t(j) as f32));
            }
        }
        if !any_normal {
            return Err(format!("patch {} has no normal anywhere: its control points do not span a surface", k + 1));
        }
        // Two triangles per cell, counter-clockwise seen from the front; none reduced to a segment
        let index = |i: u32, j: u32| base + j * (steps + 1) + i;
        for j in 0..steps {
            for i in 0..steps {
                let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
                for tri in [[a, b, c], [a, c, d]] {
                    let p = tri.map(|v| mesh.positions[v as usize]);
                    if p[0] != p[1] && p[1] != p[2] && p[2] != p[0] {
                        mesh.triangles.push(tri);
                    }
                }
            }
        }
    }
    Ok(Tessellation { mesh, steps })
}

/// The words of a line of a patch file: numbers separated by commas and
/// spaces, with anything after `#` a comment.
fn words(line: &str) -> impl Iterator<Item = &str> {
    line.split('#').next().unwrap_or("").split(|c: char| c == ',' || c.is_whitespace()).filter(|w| !w.is_empty())
}

/// Reads the patches of a patch file's text (see the module doc); errors
/// name the line.
pub fn parse_patches(text: &str) -> Result<Vec<BezierPatch>, String> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| words(l).next().is_some());
    let mut next_line = |what: &str| lines.next().ok_or_else(|| format!("the file ends before {what}"));
    // A count alone on its line
    let count = |(number, line): (usize, &str), what: &str| -> Result<usize, String> {
        let w: Vec<&str> = words(line).collect();
        match w.as_slice() {
            [n] => n.parse().map_err(|_| format!("line {number}: expected the number of {what}, found `{n}`")),
            _ => Err(format!("line {number}: expected the number of {what} alone on the line")),
        }
    };
    let num_patches = count(next_line("the number of patches")?, "patches")?;
    if num_patches == 0 {
        return Err("the file has no patches".to_owned());
    }
    // Every patch and point takes a line of the text: a count that says more
    // would reserve memory the text cannot fill (or more than there is)
    let mut indices = Vec::with_capacity(num_patches.min(text.len()));
    for k in 0..num_patches {
        let (number, line) = next_line(&format!("patch {} of {num_patches}", k + 1))?;
        let w: Vec<&str> = words(line).collect();
        if w.len() != 16 {
            return Err(format!("line {number}: a patch has 16 point indices, not {}", w.len()));
        }
        let parsed: Result<Vec<usize>, String> = w
            .iter()
            .map(|s| match s.parse::<usize>() {
                Ok(i) if i >= 1 => Ok(i),
                _ => Err(format!("line {number}: `{s}` is not a point index (they count from 1)")),
            })
            .collect();
        indices.push((number, parsed?));
    }
    let num_points = count(next_line("the number of points")?, "points")?;
    let mut points = Vec::with_capacity(num_points.min(text.len()));
    for k in 0..num_points {
        let (number, line) = next_line(&format!("point {} of {num_points}", k + 1))?;
        let w: Vec<&str> = words(line).collect();
        let xyz: Option<Vec<f64>> = w.iter().map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite())).collect();
        match xyz {
            Some(c) if c.len() == 3 => points.push(DVec3::new(c[0], c[1], c[2])),
            _ => return Err(format!("line {number}: expected a point `x, y, z` of three finite numbers")),
        }
    }
    if let Some((number, _)) = lines.next() {
        return Err(format!("line {number}: text after the last of the {num_points} points"));
    }
    // Resolve the indices
    indices
        .into_iter()
        .map(|(number, idx)| {
            let mut p = [DVec3::ZERO; 16];
            for (slot, &i) in p.iter_mut().zip(&idx) {
                *slot = *points.get(i - 1).ok_or_else(|| {
                    format!("line {number}: point index {i}, but the file has only {num_points} points")
                })?;
            }
            Ok(BezierPatch { points: p })
        })
        .collect()
}

/// Reads the patch file at `path`.
pub fn load_patches(path: &Path) -> Result<Vec<BezierPatch>, MeshError> {
    let text = std::fs::read_to_string(path).map_err(|e| MeshError::new(path, "cannot read the file").caused_by(e))?;
    parse_patches(&text).map_err(|m| MeshError::new(path, m))
}

#[cfg(test)]
#[allow(clippy::cast_possible_truncation, reason = "grid cells of a parameter in [0, 1] times a grid size")]
mod tests {
    use std::collections::HashMap;

    use super::*;
    use crate::testing::Rng;

    /// Newell's teapot, as shipped with the scenes.
    fn teapot() -> Vec<BezierPatch> {
        parse_patches(include_str!("../../scenes/meshes/teapot.patches")).unwrap()
    }

    /// The f32 grid point's distance from the interpolant of the cell it
    /// lies in, for the worst of `samples` random parameters per patch.
    fn worst_deviation(patches: &[BezierPatch], t: &Tessellation, samples: usize, rng: &mut Rng) -> f64 {
        let n = t.steps;
        let stride = ((n + 1) * (n + 1)) as usize;
        let mut worst = 0.0f64;
        for (k, patch) in patches.iter().enumerate() {
            let grid = |i: u32, j: u32| t.mesh.positions[k * stride + (j * (n + 1) + i) as usize].as_dvec3();
            for _ in 0..samples {
                let (u, v) = (f64::from(rng.unit()), f64::from(rng.unit()));
                let (x, y) = (u * f64::from(n), v * f64::from(n));
                let (i, j) = ((x.floor() as u32).min(n - 1), (y.floor() as u32).min(n - 1));
                let (a, b) = (x - f64::from(i), y - f64::from(j));
                // The cell's two triangles: (i,j) (i+1,j) (i+1,j+1) below the diagonal, else (i,j) (i+1,j+1) (i,j+1)
                let p = if a >= b {
                    grid(i, j) + (grid(i + 1, j) - grid(i, j)) * (a - b) + (grid(i + 1, j + 1) - grid(i, j)) * b
                } else {
                    grid(i, j) + (grid(i + 1, j + 1) - grid(i, j)) * a + (grid(i, j + 1) - grid(i, j)) * (b - a)
                };
                worst = worst.max((p - patch.eval(u, v).0).length());
            }
        }
        worst
    }

    #[test]
    fn the_teapot_file_reads_as_newells_32_patches() {
        let patches = teapot();
        assert_eq!(patches.len(), 32);
        // The rim's first corner and the bottom's centre
        assert_eq!(patches[0].points[0], DVec3::new(1.4, 0.0, 2.4));
        assert_eq!(patches[28].points[0], DVec3::ZERO);
    }

    #[test]
    fn the_tessellation_stays_within_its_flatness() {
        let patches = teapot();
        let mut rng = Rng(5);
        for flatness in [0.05, 0.01, 0.002] {
            let t = tessellate(&patches, flatness).unwrap();
            let worst = worst_deviation(&patches, &t, 2000, &mut rng);
            eprintln!(
                "FIGURE patch_tessellation: flatness={flatness} steps={} triangles={} worst_deviation={worst:e}",
                t.steps,
                t.mesh.triangles.len()
            );
            assert!(worst <= flatness, "flatness {flatness}: deviation {worst}");
            // The bound is not wasteful: the grid is within a few times what it must be
            assert!(worst > flatness / 40.0, "flatness {flatness}: deviation {worst} is far below the bound");
        }
    }

    #[test]
    fn shared_edges_give_bitwise_equal_vertices() {
        let patches = teapot();
        let t = tessellate(&patches, 0.01).unwrap();
        let n = t.steps as usize;
        let stride = (n + 1) * (n + 1);
        // Every patch's four edges, by their control points, with the grid vertices along them
        let mut edges: HashMap<Vec<[u64; 3]>, Vec<Vec<[u32; 3]>>> = HashMap::new();
        for (k, patch) in patches.iter().enumerate() {
            let p = |r: usize, c: usize| patch.points[4 * r + c];
            let v = |i: usize, j: usize| t.mesh.positions[k * stride + j * (n + 1) + i].to_array().map(f32::to_bits);
            let sides: [([DVec3; 4], Vec<[u32; 3]>); 4] = [
                ([p(0, 0), p(0, 1), p(0, 2), p(0, 3)], (0..=n).map(|i| v(i, 0)).collect()),
                ([p(3, 0), p(3, 1), p(3, 2), p(3, 3)], (0..=n).map(|i| v(i, n)).collect()),
                ([p(0, 0), p(1, 0), p(2, 0), p(3, 0)], (0..=n).map(|j| v(0, j)).collect()),
                ([p(0, 3), p(1, 3), p(2, 3), p(3, 3)], (0..=n).map(|j| v(n, j)).collect()),
            ];
            for (points, mut vertices) in sides {
                let (canon, reversed) = canonical_edge(points);
                if reversed {
                    vertices.reverse();
                }
                edges.entry(canon.iter().map(|q| q.to_array().map(f64::to_bits)).collect()).or_default().push(vertices);
            }
        }
        let mut shared = 0;
        for sides in edges.values().filter(|s| s.len() > 1) {
            shared += 1;
            assert!(sides.iter().all(|s| s == &sides[0]), "an edge shared by {} patches differs", sides.len());
        }
        eprintln!("FIGURE patch_seams: shared_edges={shared} bitwise_equal=all");
        // The body, rim, lid, bottom, handle and spout are joined along many edges
        assert!(shared >= 40, "only {shared} shared edges");
    }

    #[test]
    fn normals_are_the_exact_surfaces_and_face_the_front() {
        let patches = teapot();
        let t = tessellate(&patches, 0.01).unwrap();
        let n = t.steps;
        let stride = ((n + 1) * (n + 1)) as usize;
        let (mut worst_inside, mut worst_edge) = (0.0f64, 0.0f64);
        for (k, patch) in patches.iter().enumerate() {
            for j in 0..=n {
                for i in 0..=n {
                    let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                    let got = t.mesh.normals[k * stride + (j * (n + 1) + i) as usize].as_dvec3();
                    // Against the cross product of central differences; on the patch's edges
                    // (collapsed ones included) a hair inside it
                    let on_edge = i == 0 || j == 0 || i == n || j == n;
                    let (u, v) = (u.clamp(1e-3, 1.0 - 1e-3), v.clamp(1e-3, 1.0 - 1e-3));
                    let h = 1e-6;
                    let du = patch.eval(u + h, v).0 - patch.eval(u - h, v).0;
                    let dv = patch.eval(u, v + h).0 - patch.eval(u, v - h).0;
                    let err = (got - du.cross(dv).normalize()).length();
                    if on_edge {
                        worst_edge = worst_edge.max(err);
                    } else {
                        worst_inside = worst_inside.max(err);
                    }
                }
            }
        }
        eprintln!("FIGURE patch_normals: max_normal_err_inside={worst_inside:e} max_normal_err_edges={worst_edge:e}");
        assert!(worst_inside < 1e-6, "normal error {worst_inside}");
        // On the edges the reference is 1e-3 inside, where the normal has turned by about that
        // much of the curvature, and at a collapsed edge the normal is the limit's direction
        assert!(worst_edge < 2e-2, "normal error on edges {worst_edge}");
        // The body's normals face away from the axis (the teapot's z is up)
        let (p, _, _) = patches[4].eval(0.5, 0.5);
        let normal = patches[4].normal(0.5, 0.5).unwrap();
        assert!(normal.dot(DVec3::new(p.x, p.y, 0.0)) > 0.0);
    }

    #[test]
    fn collapsed_edges_leave_no_degenerate_triangles() {
        let t = tessellate(&teapot(), 0.01).unwrap();
        let mut mesh = t.mesh.clone();
        mesh.validate().unwrap();
        assert_eq!(mesh.dropped_degenerate, 0);
        assert_eq!(mesh.triangles.len(), t.mesh.triangles.len());
        assert!(mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn bad_files_say_which_line() {
        let cases = [
            ("", "ends before the number of patches"),
            ("1\n1 2 3\n", "line 2: a patch has 16 point indices, not 3"),
            ("1\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 0\n", "line 2: `0` is not a point index"),
            ("1\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16\n2\n0,0,0\n1,1\n", "line 5: expected a point"),
            (
                "1\n1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 17\n1\n0,0,0\n",
                "line 2: point index 17, but the file has only 1 points",
            ),
            ("1\n1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\n1\n0,0,0\n9\n", "line 5: text after the last"),
            ("two\n", "line 1: expected the number of patches, found `two`"),
        ];
        for (text, want) in cases {
            let err = parse_patches(text).unwrap_err();
            assert!(err.contains(want), "{text:?}: {err}");
        }
        // Comments and blank lines are skipped
        let ok = "# a flat patch\n1\n\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 # rows of four\n16\n";
        let points: String = (0..16).map(|k| format!("{}, 0, {}\n", k % 4, k / 4)).collect();
        assert_eq!(parse_patches(&format!("{ok}{points}")).unwrap().len(), 1);
    }

    #[test]
    fn a_flat_patch_needs_one_step_and_a_patch_without_area_is_refused() {
        let flat = BezierPatch { points: std::array::from_fn(|k| DVec3::new((k % 4) as f64, 0.0, (k / 4) as f64)) };
        assert_eq!(flat.steps_for(1e-6), 1);
        let t = tessellate(&[flat], 1e-3).unwrap();
        assert_eq!(t.mesh.triangles.len(), 2);
        // u along +x, v along +z: the front is +x cross +z = -y
        assert!(t.mesh.normals.iter().all(|n| (*n - Vec3::NEG_Y).length() < 1e-6));
        let point = BezierPatch { points: [DVec3::ONE; 16] };
        assert!(tessellate(&[point], 1e-3).unwrap_err().contains("no normal"));
    }
}
