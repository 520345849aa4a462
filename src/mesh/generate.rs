//! Procedural meshes for tests and benchmarks, and an OBJ writer.
//!
//! Every generator is deterministic (the same arguments give the same
//! mesh, bit for bit) and lays its vertices out on a (u, v) grid with one
//! extra column (and row, where the surface wraps) duplicating the seam, so
//! that uvs run from 0 to 1 without a jump. The duplicated vertices copy
//! the first column's positions and normals exactly, so welding by position
//! closes the surface: every edge is then shared by two triangles.
//! Triangles are counter-clockwise seen from outside (the side the normals
//! point to).

use std::io::{BufWriter, Write};
use std::path::Path;

use glam::{Vec2, Vec3};

use super::Mesh;

/// Spatial frequency of the sphere's bump pattern.
const BUMP_FREQUENCY: f32 = 6.0;

/// The sphere's bump pattern at the unit direction `u`, and its gradient
/// in 3D. A function of the direction rather than of (theta, phi), so the
/// bumped surface stays smooth at the poles.
fn bump_pattern(u: Vec3) -> (f32, Vec3) {
    let k = BUMP_FREQUENCY;
    let (sx, cx) = (k * u.x).sin_cos();
    let (sy, cy) = (k * u.y).sin_cos();
    let (sz, cz) = (k * u.z).sin_cos();
    (sx * sy * sz, k * Vec3::new(cx * sy * sz, sx * cy * sz, sx * sy * cz))
}

/// A unit sphere centred at the origin, its radius perturbed to
/// `1 + bump * g(u)` with `g(u) = sin(6x) sin(6y) sin(6z)` at the unit
/// direction `u = (x, y, z)`; `bump` below 1 keeps the surface star-shaped.
///
/// `segments` (at least 3) around the y axis, `rings` (at least 2) bands
/// from pole to pole: `2 * segments * (rings - 1)` triangles (the bands at
/// the poles have one triangle per segment). Normals are analytic: for
/// `p = r(u) u` the normal is along `r u - grad_s r`, the surface gradient
/// of the radius on the unit sphere.
pub fn uv_sphere(segments: u32, rings: u32, bump: f32) -> Mesh {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let columns = segments + 1;
    let mut mesh = Mesh::default();
    let vertex_count = (columns * (rings + 1)) as usize;
    mesh.positions.reserve(vertex_count);
    mesh.normals.reserve(vertex_count);
    mesh.uvs.reserve(vertex_count);

    // Place the vertices, ring by ring from the north pole
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        let (sin_theta, cos_theta) = if i == rings { (0.0, -1.0) } else { theta.sin_cos() };
        let first = mesh.positions.len();
        for j in 0..=segments {
            if j == segments {
                // Close the seam with exact copies of the first column
                let (p, n) = (mesh.positions[first], mesh.normals[first]);
                mesh.positions.push(p);
                mesh.normals.push(n);
            } else {
                let phi = std::f32::consts::TAU * j as f32 / segments as f32;
                let (sin_phi, cos_phi) = phi.sin_cos();
                // The poles are written exactly: 0 * sin(phi) would give -0.0 for half of them
                let u = if i == 0 || i == rings {
                    Vec3::new(0.0, cos_theta, 0.0)
                } else {
                    Vec3::new(sin_theta * cos_phi, cos_theta, sin_theta * sin_phi)
                };
                let (g, gradient) = bump_pattern(u);
                let r = 1.0 + bump * g;
                let tangential = gradient - gradient.dot(u) * u;
                mesh.positions.push(r * u);
                mesh.normals.push((r * u - bump * tangential).normalize());
            }
            mesh.uvs.push(Vec2::new(j as f32 / segments as f32, i as f32 / rings as f32));
        }
    }

    // Connect them: two triangles per cell, one in the bands at the poles
    mesh.triangles.reserve((2 * segments * (rings - 1)) as usize);
    let at = |i: u32, j: u32| i * columns + j;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
            if i != rings - 1 {
                mesh.triangles.push([b, d, c]);
            }
            if i != 0 {
                mesh.triangles.push([a, b, c]);
            }
        }
    }
    mesh
}

/// A [`uv_sphere`] with about `n` triangles (the nearest count the grid
/// allows), with twice as many segments as rings so cells are near square.
pub fn uv_sphere_with_triangles(n: usize, bump: f32) -> Mesh {
    // Solve 2 * (2 r) * (r - 1) = n for the ring count r
    #[expect(clippy::cast_possible_truncation, reason = "(1 + sqrt(1 + n)) / 2 < 2^31 for every usize n")]
    let rings = ((1.0 + (1.0 + n as f64).sqrt()) / 2.0).round().max(2.0) as u32;
    uv_sphere(2 * rings, rings, bump)
}

/// A torus around the y axis, centred at the origin: tube radius
/// `minor_radius` around a circle of radius `major_radius` in the xz plane;
/// `2 * major_segments * minor_segments` triangles (each at least 3).
pub fn torus(major_segments: u32, minor_segments: u32, major_radius: f32, minor_radius: f32) -> Mesh {
    let (major, minor) = (major_segments.max(3), minor_segments.max(3));
    let columns = minor + 1;
    let mut mesh = Mesh::default();

    // Place the vertices, one tube circle per major step
    for i in 0..=major {
        for j in 0..=minor {
            // The last row and column copy the first exactly
            let (i_wrapped, j_wrapped) = (i % major, j % minor);
            if i_wrapped != i || j_wrapped != j {
                let source = (i_wrapped * columns + j_wrapped) as usize;
                let (p, n) = (mesh.positions[source], mesh.normals[source]);
                mesh.positions.push(p);
                mesh.normals.push(n);
            } else {
                let (sin_u, cos_u) = (std::f32::consts::TAU * i as f32 / major as f32).sin_cos();
                let (sin_v, cos_v) = (std::f32::consts::TAU * j as f32 / minor as f32).sin_cos();
                let normal = Vec3::new(cos_v * cos_u, sin_v, cos_v * sin_u);
                let centre = Vec3::new(major_radius * cos_u, 0.0, major_radius * sin_u);
                mesh.positions.push(centre + minor_radius * normal);
                mesh.normals.push(normal);
            }
            mesh.uvs.push(Vec2::new(i as f32 / major as f32, j as f32 / minor as f32));
        }
    }

    // Connect them
    let at = |i: u32, j: u32| i * columns + j;
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
            mesh.triangles.push([a, b, c]);
            mesh.triangles.push([b, d, c]);
        }
    }
    mesh
}

/// A height field over `[-1, 1]^2` in xz: `n` cells a side (at least 1,
/// so `(n + 1)^2` vertices and `2 n^2` triangles), heights from a smooth
/// seeded value noise of amplitude about 0.2, normals from its gradient
/// (central differences of the noise). Front faces point up (+y).
pub fn height_field(n: u32, seed: u32) -> Mesh {
    let n = n.max(1);
    let columns = n + 1;
    let mut mesh = Mesh::default();
    let height = |x: f32, z: f32| 0.2 * fractal_noise(x * 2.0, z * 2.0, seed);
    let eps = 1e-3;

    // Place the vertices
    for k in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f32 / n as f32, k as f32 / n as f32);
            let (x, z) = (2.0 * s - 1.0, 2.0 * t - 1.0);
            let dh_dx = (height(x + eps, z) - height(x - eps, z)) / (2.0 * eps);
            let dh_dz = (height(x, z + eps) - height(x, z - eps)) / (2.0 * eps);
            mesh.positions.push(Vec3::new(x, height(x, z), z));
            mesh.normals.push(Vec3::new(-dh_dx, 1.0, -dh_dz).normalize());
            mesh.uvs.push(Vec2::new(s, t));
        }
    }

    // Connect them, counter-clockwise seen from above
    let at = |i: u32, k: u32| k * columns + i;
    for k in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, k), at(i, k + 1), at(i + 1, k), at(i + 1, k + 1));
            mesh.triangles.push([a, b, c]);
            mesh.triangles.push([b, d, c]);
        }
    }
    mesh
}

/// Three octaves of value noise, in about [-1, 1].
fn fractal_noise(x: f32, z: f32, seed: u32) -> f32 {
    (0..3)
        .map(|octave| value_noise(x * (1 << octave) as f32, z * (1 << octave) as f32, seed) / (1 << octave) as f32)
        .sum::<f32>()
        / 1.75
}

/// Value noise: hashed lattice values in [-1, 1] blended with the quintic
/// fade, whose zero first and second derivatives at lattice points keep the
/// surface's normals continuous.
fn value_noise(x: f32, z: f32, seed: u32) -> f32 {
    let (x0, z0) = (x.floor(), z.floor());
    let (fx, fz) = (x - x0, z - z0);
    let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let lattice = |i: i32, k: i32| {
        // Hash the lattice point with the seed (a few rounds of multiply-xorshift)
        let mut h = (i as u32).wrapping_mul(0x9e37_79b1)
            ^ (k as u32).wrapping_mul(0x85eb_ca77)
            ^ seed.wrapping_mul(0xc2b2_ae3d);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2c1b_3c6d);
        h ^= h >> 12;
        h = h.wrapping_mul(0x297a_2d39);
        h ^= h >> 15;
        h as f32 / u32::MAX as f32 * 2.0 - 1.0
    };
    #[expect(
        clippy::cast_possible_truncation,
        reason = "whole numbers (floors); one past i32 (no grid is that large) would saturate, which only changes the hash input"
    )]
    let (i, k) = (x0 as i32, z0 as i32);
    let (u, v) = (fade(fx), fade(fz));
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    lerp(lerp(lattice(i, k), lattice(i + 1, k), u), lerp(lattice(i, k + 1), lattice(i + 1, k + 1), u), v)
}

/// Writes `mesh` as an OBJ file: `v`, `vt` and `vn` lines for whatever the
/// mesh has, then one `f` line per triangle with 1-based indices (the same
/// index for position, uv and normal). Materials are not written.
pub fn write_obj(mesh: &Mesh, path: &Path) -> std::io::Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "# {} vertices, {} triangles", mesh.positions.len(), mesh.triangles.len())?;
    for p in &mesh.positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for uv in &mesh.uvs {
        writeln!(out, "vt {} {}", uv.x, uv.y)?;
    }
    for n in &mesh.normals {
        writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    let (has_uvs, has_normals) = (!mesh.uvs.is_empty(), !mesh.normals.is_empty());
    for triangle in &mesh.triangles {
        out.write_all(b"f")?;
        for &index in triangle {
            let i = index + 1;
            match (has_uvs, has_normals) {
                (true, true) => write!(out, " {i}/{i}/{i}")?,
                (true, false) => write!(out, " {i}/{i}")?,
                (false, true) => write!(out, " {i}//{i}")?,
                (false, false) => write!(out, " {i}")?,
            }
        }
        out.write_all(b"\n")?;
    }
    out.flush()
}
