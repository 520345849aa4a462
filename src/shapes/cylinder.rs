//! The cylinder x^2 + z^2 = 1 for 0 <= y <= 1, closed by caps unless the
//! primitive has `FLAG_OPEN`. Parts: 0 the side, 1 the cap at y = 0, 2 the cap at y = 1.
//!
//! Twin: `shaders/shapes/cylinder.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "cylinder"
//! base = [0, 0, 0]    # optional: centre of the y = 0 end
//! cap = [0, 1, 0]     # optional: centre of the y = 1 end
//! radius = 1.0        # optional
//! open = false        # optional: no caps
//! ```
//!
//! The closed solid is the intersection of two convex sets, and so is its
//! span along a ray: the span of `t` inside the infinite cylinder and the
//! span between the cap planes. The ray enters at the later of the two starts
//! and leaves at the earlier of the two ends, so the tags alternate by
//! construction. Testing each root against the other surface's bounds
//! instead can keep both or neither of a side root and a cap root that
//! nearly coincide at a rim, which gives enter, enter (or a lost crossing).

use glam::{Vec2, Vec3};

use super::{cap_slab, insert_capped_span, insert_open_span, CapSlab, HitList, ShapeSurface, FLAG_OPEN};
use crate::math::{disk_uv, longitude, quadratic_roots, T_FAR};

/// Every crossing of the object-space ray `o + t d` with the cylinder: the
/// entering and leaving ends of its span inside the solid, or for the open
/// cylinder the side roots between the cap planes.
pub fn intersect_cylinder(o: Vec3, d: Vec3, flags: u32) -> HitList {
    // Compute the side quadratic x^2 + z^2 - 1 (half-b form; c summed in
    // the order a GPU compiler may impose, see `shapes`)
    let a = d.x * d.x + d.z * d.z;
    let half_b = o.x * d.x + o.z * d.z;
    let c = (o.x * o.x - 1.0) + o.z * o.z;
    // Compute the discriminant as a - (o x d)_y^2 (Lagrange's identity): the
    // textbook half_b^2 - a c subtracts two terms of size |o|^2 |d|^2 and
    // loses its digits for distant rays, as for the sphere
    let cross = o.x * d.z - o.z * d.x;
    let disc = a - cross * cross;
    // Find the span of t inside the infinite cylinder (empty when in > out)
    let mut side_in = T_FAR;
    let mut side_out = -T_FAR;
    if a > 0.0 {
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            side_in = t0;
            side_out = t1;
        }
    } else if c < 0.0 {
        // A ray along the axis inside the cylinder never crosses the side
        side_in = -T_FAR;
        side_out = T_FAR;
    }
    // Find the span of t between the cap planes y = 0 and y = 1
    let CapSlab { t_in: cap_in, t_out: cap_out, part_in: cap_in_part, part_out: cap_out_part } =
        cap_slab(o.y, d.y, 0.0, 1.0, 1, 2);
    // List the crossings
    let mut hits = HitList::new();
    if flags & FLAG_OPEN != 0 {
        insert_open_span(&mut hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&mut hits, side_in, side_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    hits
}

/// The surface coordinates of the cylinder at `p` on part `part`: on the
/// side u the longitude about +y and v the height; on a cap its disk
/// (see `math::disk_uv`).
pub fn cylinder_uv(p: Vec3, part: u32) -> Vec2 {
    if part == 0 {
        return Vec2::new(longitude(p), p.y);
    }
    disk_uv(p, 1.0)
}

/// The surface point and outward normal of a hit: a cap's point with its
/// height set exactly, or the side's point projected radially onto the unit
/// circle (its height clamped to the caps), with the normal (x, 0, z).
pub fn cylinder_surface(p: Vec3, part: u32) -> ShapeSurface {
    if part == 1 {
        return ShapeSurface { p: Vec3::new(p.x, 0.0, p.z), n: Vec3::NEG_Y };
    }
    if part == 2 {
        return ShapeSurface { p: Vec3::new(p.x, 1.0, p.z), n: Vec3::Y };
    }
    // Project radially onto the side, keeping the height between the caps
    let inv_len = 1.0 / (p.x * p.x + p.z * p.z).sqrt();
    let x = p.x * inv_len;
    let z = p.z * inv_len;
    ShapeSurface { p: Vec3::new(x, p.y.clamp(0.0, 1.0), z), n: Vec3::new(x, 0.0, z) }
}

/// The cylinder as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec4};

    use super::{cylinder_surface, cylinder_uv, intersect_cylinder};
    use crate::error::SceneError;
    use crate::shapes::{axis_placement, revolution_bounds, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_CYLINDER};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "cylinder",
        keys: &["base", "cap", "radius", "open"],
        parse,
        solid: true,
        bounds: |_| Some(revolution_bounds(1.0, 0.0, 1.0)),
        csg_intervals: |_| 1,
        intersect: |prim, _, o, d| intersect_cylinder(o, d, prim.flags),
        surface: |_, _, p, part| cylinder_surface(p, part),
        shading_normal: None,
        uv: |_, _, p, part| cylinder_uv(p, part),
        wgsl_file: "shapes/cylinder.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/cylinder.wgsl"),
        wgsl_intersect: "intersect_cylinder(o, d, flags)",
        wgsl_surface: "cylinder_surface(p, part)",
        wgsl_shading_normal: None,
        wgsl_uv: "cylinder_uv(p, part)",
    };

    /// The cylinder x^2 + z^2 = 1, 0 <= y <= 1, without caps if `open`.
    pub fn shape(open: bool) -> Shape {
        Shape { kind: SHAPE_CYLINDER, flags: FLAG_OPEN * u32::from(open), params: Vec4::ZERO, data: Vec::new() }
    }

    /// The unit cylinder placed on the segment from `base` to `cap` and
    /// scaled by `radius`.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let (base, cap) = a.axis()?;
        let radius = a.positive("radius", 1.0)?;
        Ok((shape(a.flag("open")?), axis_placement(base, cap, radius)))
    }
}

/// Checks shared by the tests of the capped quadrics (cylinder, cone,
/// paraboloid, hyperboloid): an f64 reference that tests every root against
/// the clip and every cap against its disk (the textbook method, independent
/// of the span logic under test), compared ray by ray; parity and
/// alternation from outside, from inside and at the rims; and world-space
/// normals under a non-uniform scale and rotation, against the numerical
/// gradient of the placed implicit function.
///
/// Margins: a ray is skipped when its side discriminant is within 1e-5
/// (relative) of 0, a crossing meets its surface at |cos| < 1e-3, a side
/// root lies within 1e-4 (object units) in height of a rim, a cap root within
/// 1e-4 of its disk's edge, two crossings are within 1e-4 of each other in t
/// (relative), a crossing is within 1e-2 of the origin (where the relative
/// error of t is the absolute error of the origin over a tiny t), or the line passes
/// within 0.02 of an apex (where the normal turns fast).
#[cfg(test)]
pub(crate) mod capped_quadric_checks {
    use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};

    use crate::sampling::{hash_to_unit, pcg_hash};
    use crate::shapes::{tag_kind, tag_part, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE, HIT_OPEN};

    /// A planar cap: the disk of `radius` at height `y`, outward normal `sign` * y.
    pub struct Cap {
        pub y: f64,
        pub radius: f64,
        pub sign: f64,
        pub part: u32,
    }

    /// A capped quadric in f64, with the f32 routines under test.
    pub struct Subject {
        pub name: String,
        /// The side's implicit function: negative inside, gradient outward.
        pub side: Box<dyn Fn(DVec3) -> f64>,
        /// Whether a point of the side's implicit surface (or of the inside)
        /// belongs to the shape: within the clip, on the right nappe.
        pub keep: Box<dyn Fn(DVec3) -> bool>,
        /// Heights at which the side is clipped.
        pub rims: Vec<f64>,
        /// The caps (none when open).
        pub caps: Vec<Cap>,
        /// Rim circles `(y, radius)` aimed at by the parity checks (radius 0: an apex).
        pub rim_circles: Vec<(f64, f64)>,
        pub apex: Option<DVec3>,
        pub open: bool,
        /// A box around the shape.
        pub lo: DVec3,
        pub hi: DVec3,
        pub intersect: Box<dyn Fn(Vec3, Vec3) -> HitList>,
        pub surface: Box<dyn Fn(Vec3, u32) -> ShapeSurface>,
    }

    /// One crossing of the reference.
    #[derive(Clone, Copy, Debug)]
    pub struct RefHit {
        pub t: f64,
        pub part: u32,
        pub kind: u32,
        pub n: DVec3,
    }

    /// Largest errors seen over a set of rays.
    #[derive(Clone, Copy, Debug, Default)]
    pub struct Figures {
        pub max_t_rel_err: f64,
        pub max_normal_err: f64,
        pub rays: usize,
    }

    impl Figures {
        pub fn merge(&mut self, o: Figures) {
            self.max_t_rel_err = self.max_t_rel_err.max(o.max_t_rel_err);
            self.max_normal_err = self.max_normal_err.max(o.max_normal_err);
            self.rays += o.rays;
        }
    }

    /// A seeded generator of uniform numbers in [0, 1) from the PCG hash.
    pub struct Rng(u32);

    impl Rng {
        pub fn new(seed: u32) -> Self {
            Rng(seed)
        }
        pub fn unit(&mut self) -> f64 {
            self.0 = pcg_hash(self.0);
            hash_to_unit(self.0) as f64
        }
        pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.unit()
        }
        pub fn in_box(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
            DVec3::new(self.range(lo.x, hi.x), self.range(lo.y, hi.y), self.range(lo.z, hi.z))
        }
        pub fn direction(&mut self) -> DVec3 {
            loop {
                let v = self.in_box(DVec3::splat(-1.0), DVec3::splat(1.0));
                let l = v.length();
                if l > 0.1 && l <= 1.0 {
                    return v / l;
                }
            }
        }
    }

    /// The gradient of `f` at `p` by central differences.
    pub fn gradient(f: &dyn Fn(DVec3) -> f64, p: DVec3) -> DVec3 {
        let h = 1e-6;
        let g = |e: DVec3| (f(p + h * e) - f(p - h * e)) / (2.0 * h);
        DVec3::new(g(DVec3::X), g(DVec3::Y), g(DVec3::Z))
    }

    /// The angle between two directions, accurate near 0.
    pub fn angle(a: DVec3, b: DVec3) -> f64 {
        a.cross(b).length().atan2(a.dot(b))
    }

    impl Subject {
        /// Whether `p` is inside the solid.
        pub fn inside(&self, p: DVec3) -> bool {
            (self.side)(p) < 0.0 && (self.keep)(p)
        }

        fn centre(&self) -> DVec3 {
            0.5 * (self.lo + self.hi)
        }

        fn size(&self) -> f64 {
            (self.hi - self.lo).length()
        }

        /// Every crossing of the line `o + t d` (all t), in order, or `None`
        /// when the ray is within a margin of tangency, a rim or an apex.
        pub fn reference(&self, o: DVec3, d: DVec3) -> Option<Vec<RefHit>> {
            let f = &self.side;
            let mut out = Vec::new();
            if let Some(apex) = self.apex {
                let w = apex - o;
                if (w - w.dot(d) / d.dot(d) * d).length() < 0.02 {
                    return None;
                }
            }
            // Side: f(o + t d) = A t^2 + B t + C, exact for a quadratic from t = -1, 0, 1
            let (f0, fp, fm) = (f(o), f(o + d), f(o - d));
            let (qa, qb, qc) = (0.5 * (fp + fm) - f0, 0.5 * (fp - fm), f0);
            let disc = qb * qb - 4.0 * qa * qc;
            if disc.abs() <= 1e-5 * (qb * qb + (4.0 * qa * qc).abs()) {
                return None;
            }
            if disc > 0.0 {
                let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                let mut roots = vec![qc / q];
                if qa != 0.0 {
                    roots.push(q / qa);
                }
                for t in roots {
                    let p = o + t * d;
                    if self.rims.iter().any(|&y| (p.y - y).abs() < 1e-4) {
                        return None;
                    }
                    if !(self.keep)(p) {
                        continue;
                    }
                    let g = gradient(f.as_ref(), p);
                    let cos = g.dot(d) / (g.length() * d.length());
                    if cos.abs() < 1e-3 {
                        return None;
                    }
                    let kind = if self.open {
                        HIT_OPEN
                    } else if cos < 0.0 {
                        HIT_ENTER
                    } else {
                        HIT_LEAVE
                    };
                    out.push(RefHit { t, part: 0, kind, n: g });
                }
            }
            // Caps: the plane's root, kept inside its disk
            for cap in &self.caps {
                if d.y.abs() < 1e-3 * d.length() {
                    return None;
                }
                let t = (cap.y - o.y) / d.y;
                let p = o + t * d;
                let rho = (p.x * p.x + p.z * p.z).sqrt();
                if (rho - cap.radius).abs() < 1e-4 {
                    return None;
                }
                if rho < cap.radius {
                    let kind = if cap.sign * d.y < 0.0 { HIT_ENTER } else { HIT_LEAVE };
                    out.push(RefHit { t, part: cap.part, kind, n: DVec3::new(0.0, cap.sign, 0.0) });
                }
            }
            out.sort_by(|a, b| a.t.total_cmp(&b.t));
            for w in out.windows(2) {
                if (w[1].t - w[0].t).abs() < 1e-4 * w[1].t.abs().max(1e-3) {
                    return None;
                }
            }
            if out.iter().any(|h| (h.t * d.length()).abs() < 1e-2) {
                return None;
            }
            out.retain(|h| h.t > 0.0);
            Some(out)
        }

        /// A random ray: from a shell around the shape (or, one in four, from
        /// inside its box) towards a point of its box, with a direction of
        /// random length (object-space directions are not unit).
        fn random_ray(&self, rng: &mut Rng) -> (Vec3, Vec3) {
            let (lo, hi) = (self.lo, self.hi);
            let margin = 0.3 * (hi - lo);
            let o = if rng.unit() < 0.25 {
                rng.in_box(lo - margin, hi + margin)
            } else {
                self.centre() + rng.direction() * self.size() * rng.range(1.0, 3.0)
            };
            let target = rng.in_box(lo - margin, hi + margin);
            let d = (target - o).normalize() * rng.range(0.5, 2.0);
            (o.as_vec3(), d.as_vec3())
        }

        /// Random rays against the reference: same crossings, same tags, t
        /// and normals within tolerance. Returns the largest errors.
        pub fn compare_random_rays(&self, seed: u32, n: usize) -> Figures {
            let mut rng = Rng::new(seed);
            let mut fig = Figures::default();
            let (mut with_hits, mut misses) = (0, 0);
            for _ in 0..n {
                let (o, d) = self.random_ray(&mut rng);
                let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
                let Some(reference) = self.reference(o64, d64) else {
                    continue;
                };
                let hits = (self.intersect)(o, d);
                assert_eq!(
                    hits.count as usize,
                    reference.len(),
                    "{}: o {o} d {d}: got {hits:?}, reference {reference:?}",
                    self.name
                );
                for (i, r) in reference.iter().enumerate() {
                    let (t, tag) = (hits.t[i], hits.tag[i]);
                    assert_eq!(
                        (tag_part(tag), tag_kind(tag)),
                        (r.part, r.kind),
                        "{}: crossing {i}, o {o} d {d}: got {hits:?}, reference {reference:?}",
                        self.name
                    );
                    let t_err = (t as f64 - r.t).abs() / r.t;
                    let s = (self.surface)(o + t * d, tag_part(tag));
                    let n_err = angle(s.n.as_dvec3(), r.n);
                    assert!(s.p.is_finite() && s.n.is_finite(), "{}: non-finite surface {s:?}", self.name);
                    fig.max_t_rel_err = fig.max_t_rel_err.max(t_err);
                    fig.max_normal_err = fig.max_normal_err.max(n_err);
                }
                if reference.is_empty() {
                    misses += 1;
                } else {
                    with_hits += 1;
                }
                fig.rays += 1;
            }
            assert!(with_hits > n / 10 && misses > n / 20, "{}: hits {with_hits} misses {misses}", self.name);
            assert!(fig.rays > n * 8 / 10, "{}: only {} of {n} rays compared", self.name, fig.rays);
            assert!(fig.max_t_rel_err < 1e-4, "{}: t error {:e}", self.name, fig.max_t_rel_err);
            assert!(fig.max_normal_err < 1e-3, "{}: normal error {:e}", self.name, fig.max_normal_err);
            fig
        }

        /// Asserts that the crossings of a ray starting inside (or outside)
        /// alternate, starting with a leave (an enter), and end outside; for
        /// an open shape that every crossing is tagged open on the side.
        pub fn check_sequence(&self, hits: &HitList, starts_inside: bool, what: &str) {
            let n = hits.count as usize;
            for i in 0..n {
                assert!(hits.t[i].is_finite() && hits.t[i] > 0.0, "{}: {what}: bad t in {hits:?}", self.name);
                if i > 0 {
                    assert!(hits.t[i] >= hits.t[i - 1], "{}: {what}: unsorted {hits:?}", self.name);
                }
                let kind = tag_kind(hits.tag[i]);
                if self.open {
                    assert_eq!((kind, tag_part(hits.tag[i])), (HIT_OPEN, 0), "{}: {what}: {hits:?}", self.name);
                } else {
                    let entering = (i % 2 == 0) != starts_inside;
                    let expected = if entering { HIT_ENTER } else { HIT_LEAVE };
                    assert_eq!(kind, expected, "{}: {what}: crossing {i} of {hits:?}", self.name);
                }
            }
            if !self.open {
                assert_eq!(n % 2 == 1, starts_inside, "{}: {what}: odd parity {hits:?}", self.name);
            }
        }

        /// Parity and alternation from outside, from inside, and for rays
        /// through the rims (and apex) with jitter from 0 to 1e-4.
        pub fn check_parity(&self, seed: u32, n: usize) {
            let mut rng = Rng::new(seed);
            let (lo, hi) = (self.lo, self.hi);
            let margin = 0.3 * (hi - lo);
            // From outside the box
            for _ in 0..n {
                let o = self.centre() + rng.direction() * self.size() * rng.range(0.6, 3.0);
                let d = (rng.in_box(lo - margin, hi + margin) - o).normalize() * rng.range(0.5, 2.0);
                let hits = (self.intersect)(o.as_vec3(), d.as_vec3());
                self.check_sequence(&hits, false, &format!("outside o {o} d {d}"));
            }
            // From inside the solid
            let mut inside_points = Vec::new();
            while inside_points.len() < n {
                let p = rng.in_box(lo, hi);
                if self.inside(p) && (self.side)(p) < -1e-3 {
                    inside_points.push(p);
                }
            }
            for &o in &inside_points {
                let d = rng.direction() * rng.range(0.5, 2.0);
                let hits = (self.intersect)(o.as_vec3(), d.as_vec3());
                self.check_sequence(&hits, !self.open, &format!("inside o {o} d {d}"));
            }
            // Through the rims, from far outside and from inside
            for (i, &(y, radius)) in self.rim_circles.iter().cycle().take(n).enumerate() {
                let phi = rng.range(0.0, std::f64::consts::TAU);
                let jitter = [0.0, 1e-7, 1e-6, 1e-5, 1e-4][i % 5];
                let rim = DVec3::new(radius * phi.cos(), y, radius * phi.sin()) + jitter * rng.direction();
                let d = rng.direction() * rng.range(0.5, 2.0);
                let o = rim - d * (3.0 * self.size() / d.length());
                let hits = (self.intersect)(o.as_vec3(), d.as_vec3());
                self.check_sequence(&hits, false, &format!("rim from outside o {o} d {d}"));
                let o = inside_points[i];
                let d = (rim - o) * rng.range(0.5, 2.0);
                let hits = (self.intersect)(o.as_vec3(), d.as_vec3());
                self.check_sequence(&hits, !self.open, &format!("rim from inside o {o} d {d}"));
            }
        }

        /// World-space normals of the shape placed by a non-uniform scale,
        /// a rotation and a translation, against the central-difference
        /// gradient of the placed implicit function in f64. Returns the
        /// largest errors.
        pub fn check_transformed_normals(&self, seed: u32, n: usize) -> Figures {
            let world_from_object = DMat4::from_scale_rotation_translation(
                DVec3::new(0.6, 1.8, 1.1),
                DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.8),
                DVec3::new(0.3, -0.4, 0.2),
            );
            // As the renderer does: the inverse and the normal matrix in f64, stored in f32
            let object_from_world = world_from_object.inverse();
            let object_from_world32 = object_from_world.as_mat4();
            let normal_from_object32 = DMat3::from_mat4(object_from_world).transpose().as_mat3();
            let mut rng = Rng::new(seed);
            let mut fig = Figures::default();
            let world_centre = world_from_object.transform_point3(self.centre());
            for _ in 0..n {
                let target = world_from_object.transform_point3(rng.in_box(self.lo, self.hi));
                let o_world = (world_centre + rng.direction() * 3.0 * self.size()).as_vec3();
                let d_world = (target - o_world.as_dvec3()).normalize().as_vec3();
                // Intersect in object space as the renderer does
                let o = (object_from_world32 * o_world.extend(1.0)).truncate();
                let d = (object_from_world32 * d_world.extend(0.0)).truncate();
                let hits = (self.intersect)(o, d);
                // The reference ray, moved into object space in f64
                let (o64, d64) = (o_world.as_dvec3(), d_world.as_dvec3());
                let ro = object_from_world.transform_point3(o64);
                let rd = object_from_world.transform_vector3(d64);
                let Some(reference) = self.reference(ro, rd) else {
                    continue;
                };
                let Some(first) = reference.first() else {
                    continue;
                };
                // The f32 object-space ray may differ from the f64 one by rounding near an edge
                if hits.count == 0 {
                    panic!("{}: missed, world o {o_world} d {d_world}, reference {first:?}", self.name);
                }
                assert_eq!(tag_part(hits.tag[0]), first.part, "{}: {hits:?} vs {first:?}", self.name);
                let t = hits.t[0];
                let t_err = (t as f64 - first.t).abs() / first.t;
                // The reference normal: gradient of the placed implicit function
                let implicit: Box<dyn Fn(DVec3) -> f64> = if first.part == 0 {
                    Box::new(|x: DVec3| (self.side)(object_from_world.transform_point3(x)))
                } else {
                    let cap = self.caps.iter().find(|c| c.part == first.part).unwrap();
                    let (y, sign) = (cap.y, cap.sign);
                    Box::new(move |x: DVec3| sign * (object_from_world.transform_point3(x).y - y))
                };
                let x = o64 + first.t * d64;
                let n_ref = gradient(implicit.as_ref(), x);
                let s = (self.surface)(o + t * d, tag_part(hits.tag[0]));
                let n_world = (normal_from_object32 * s.n).normalize();
                assert!(n_world.is_finite(), "{}: non-finite normal", self.name);
                let n_err = angle(n_world.as_dvec3(), n_ref);
                fig.max_t_rel_err = fig.max_t_rel_err.max(t_err);
                fig.max_normal_err = fig.max_normal_err.max(n_err);
                fig.rays += 1;
            }
            assert!(fig.rays > n / 5, "{}: only {} transformed rays hit", self.name, fig.rays);
            assert!(fig.max_t_rel_err < 1e-4, "{}: world t error {:e}", self.name, fig.max_t_rel_err);
            assert!(fig.max_normal_err < 1e-3, "{}: world normal error {:e}", self.name, fig.max_normal_err);
            fig
        }
    }

    /// The three property tests every capped quadric runs, over
    /// `$variants` (an iterator of `(index, Subject)`, evaluated once per
    /// test): the f64 comparison on `$rays.0` seeded random rays, parity on
    /// `$rays.1`, and world-space normals on `$rays.1`, each variant seeded
    /// with its index plus `$seeds.0`, `.1` and `.2`. Each prints its figures
    /// as `FIGURE $name ...`.
    macro_rules! capped_quadric_tests {
        ($name:literal, $variants:expr, seeds = ($s1:expr, $s2:expr, $s3:expr), rays = ($n1:expr, $n2:expr)) => {
            #[test]
            fn matches_f64_on_seeded_random_rays() {
                let mut fig = Figures::default();
                for (i, s) in $variants {
                    fig.merge(s.compare_random_rays($s1 + i, $n1));
                }
                eprintln!(
                    concat!("FIGURE ", $name, ": max_t_rel_err={:e} max_normal_err={:e} rays={}"),
                    fig.max_t_rel_err, fig.max_normal_err, fig.rays
                );
            }

            #[test]
            fn crossings_alternate_from_outside_inside_and_at_rims() {
                for (i, s) in $variants {
                    s.check_parity($s2 + i, $n2);
                }
            }

            #[test]
            fn normals_survive_non_uniform_scale_and_rotation() {
                let mut fig = Figures::default();
                for (i, s) in $variants {
                    fig.merge(s.check_transformed_normals($s3 + i, $n2));
                }
                eprintln!(
                    concat!("FIGURE ", $name, " world_normals: max_t_rel_err={:e} max_normal_err={:e} rays={}"),
                    fig.max_t_rel_err, fig.max_normal_err, fig.rays
                );
            }
        };
    }
    pub(crate) use capped_quadric_tests;
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::capped_quadric_checks::{capped_quadric_tests, Cap, Figures, Subject};
    use super::*;
    #[allow(unused_imports)]
    use crate::shapes::{hit_tag, HIT_ENTER, HIT_LEAVE, HIT_OPEN};
    use crate::shapes::{tag_kind, tag_part};
    use glam::DVec3;

    fn subject(open: bool) -> Subject {
        let flags = if open { FLAG_OPEN } else { 0 };
        let caps = if open {
            vec![]
        } else {
            vec![Cap { y: 0.0, radius: 1.0, sign: -1.0, part: 1 }, Cap { y: 1.0, radius: 1.0, sign: 1.0, part: 2 }]
        };
        Subject {
            name: format!("cylinder open={open}"),
            side: Box::new(|p: DVec3| p.x * p.x + p.z * p.z - 1.0),
            keep: Box::new(|p: DVec3| (0.0..=1.0).contains(&p.y)),
            rims: vec![0.0, 1.0],
            caps,
            rim_circles: vec![(0.0, 1.0), (1.0, 1.0)],
            apex: None,
            open,
            lo: DVec3::new(-1.0, 0.0, -1.0),
            hi: DVec3::new(1.0, 1.0, 1.0),
            intersect: Box::new(move |o, d| intersect_cylinder(o, d, flags)),
            surface: Box::new(cylinder_surface),
        }
    }

    capped_quadric_tests!(
        "cylinder",
        [false, true].into_iter().enumerate().map(|(i, open)| (i as u32, subject(open))),
        seeds = (11, 21, 31),
        rays = (40_000, 20_000)
    );

    #[test]
    fn closed_forms_and_rims() {
        // Across the middle: enter and leave through the side
        let h = intersect_cylinder(Vec3::new(-3.0, 0.5, 0.0), Vec3::X, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        // Down the axis: in through the top cap, out through the base
        let h = intersect_cylinder(Vec3::new(0.2, 3.0, 0.1), Vec3::new(0.0, -2.0, 0.0), 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.0, 1.5));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(2, HIT_ENTER), hit_tag(1, HIT_LEAVE)));
        // From inside only the leaving crossing is ahead: the top cap at (0.5, 1, 0)
        let h = intersect_cylinder(Vec3::new(0.0, 0.5, 0.0), Vec3::new(1.0, 1.0, 0.0), 0);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 0.5, hit_tag(2, HIT_LEAVE)));
        // Open: both side crossings of a ray through the empty caps, none on the axis
        let h = intersect_cylinder(Vec3::new(-3.0, 0.5, 0.0), Vec3::X, FLAG_OPEN);
        assert_eq!((h.count, h.tag[0], h.tag[1]), (2, hit_tag(0, HIT_OPEN), hit_tag(0, HIT_OPEN)));
        assert_eq!(intersect_cylinder(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y, FLAG_OPEN).count, 0);
        // Exactly through the rim: one enter, one leave, whichever part owns it
        for d in [Vec3::new(1.0, 1.0, 0.0), Vec3::new(1.0, 0.5, 0.0), Vec3::new(1.0, 2.0, 0.3)] {
            let o = Vec3::new(-1.0, 0.0, 0.0) - 2.0 * d;
            let h = intersect_cylinder(o, d, 0);
            assert_eq!(h.count, 2, "{h:?}");
            assert_eq!((tag_kind(h.tag[0]), tag_kind(h.tag[1])), (HIT_ENTER, HIT_LEAVE));
            assert!((h.t[0] - 2.0).abs() < 1e-5, "{h:?}");
        }
        // Grazing the rim from outside along the cap plane: nothing, or a pair
        let h = intersect_cylinder(Vec3::new(-3.0, 1.0, 0.0), Vec3::X, 0);
        assert!(h.count == 0 || (h.count == 2 && tag_kind(h.tag[0]) == HIT_ENTER), "{h:?}");
    }

    #[test]
    fn surface_snaps_caps_and_projects_the_side() {
        let s = cylinder_surface(Vec3::new(0.3, 1.0e-7, 0.2), 1);
        assert_eq!((s.p.y, s.n), (0.0, Vec3::NEG_Y));
        let s = cylinder_surface(Vec3::new(0.3, 0.9999999, 0.2), 2);
        assert_eq!((s.p.y, s.n), (1.0, Vec3::Y));
        let s = cylinder_surface(Vec3::new(0.6, 1.0000001, 0.8000001), 0);
        assert!((s.p.x * s.p.x + s.p.z * s.p.z - 1.0).abs() < 1e-6 && s.p.y == 1.0);
        assert_eq!(tag_part(hit_tag(2, HIT_LEAVE)), 2);
    }
}
