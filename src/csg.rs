//! Constructive solid geometry by interval lists. Twin: `shaders/csg.wgsl`.
//!
//! Each leaf (a closed primitive) turns its sorted crossings into the
//! intervals of the ray that lie inside it (a leading leave means the ray
//! started inside: the interval opens at t = 0; a trailing enter means it
//! never leaves: the interval closes at `T_FAR`). A node combines its
//! children's lists by its set operation in one sweep over their boundaries
//! in t order. The surface hit is the first boundary of the root's list with
//! t > 0, with the primitive and tag that own it.
//!
//! A tree is stored as a postfix program in the shape-data buffer (see
//! [`program`]), evaluated with an explicit stack of lists: WGSL has no
//! recursion. Lists have a fixed capacity, [`CSG_MAX_INTERVALS`]; the
//! validation bounds every node's list ([`TreeBound`]) and refuses a tree
//! that could overflow it or the stack, so nothing is ever clipped silently.
//!
//! The operations:
//! - `union`: everything inside either child; the children's surfaces inside
//!   the union stay (a boundary there splits the interval in two touching
//!   ones), so a transparent union shows its inner surfaces (POV-Ray's
//!   `union`);
//! - `merge`: the same solid without the inner surfaces;
//! - `intersection`: inside all children;
//! - `difference`: inside the first child and none of the others; the
//!   surfaces of the subtracted children are seen from their inside, so
//!   their boundaries carry [`HIT_FLIP`] and the shading normal is reversed.
//!
//! Coincident faces: floating-point noise makes a cutter that shares a face
//! with its base leave slivers of the base a few ulps thick, which show as
//! speckle. After every operation, intervals shorter than
//! [`CSG_EPSILON`] times their far end's distance are removed (and for
//! `merge`, gaps that short are closed), so a shared face resolves to the
//! result the exact arithmetic would give: the cut goes through.

use glam::Vec4;

use crate::math::{Ray, T_FAR};
use crate::shapes::{intersect_primitive, HitList, Shape, HIT_ENTER, HIT_FLIP, HIT_LEAVE};
use crate::shared::{Hit, PrimitiveRecord, NO_PRIMITIVE};

/// Program opcode: push the intervals of the leaf primitive in the operand.
pub const CSG_LEAF: u32 = 0;
/// Program opcode and node operation: union, keeping inner surfaces.
pub const CSG_UNION: u32 = 1;
/// Program opcode and node operation: intersection.
pub const CSG_INTERSECTION: u32 = 2;
/// Program opcode and node operation: first operand minus the second.
pub const CSG_DIFFERENCE: u32 = 3;
/// Program opcode and node operation: union without inner surfaces.
pub const CSG_MERGE: u32 = 4;

/// Capacity of an interval list: the most disjoint (or touching) intervals
/// any node of a tree may produce along one ray.
pub const CSG_MAX_INTERVALS: usize = 16;
/// Depth of the evaluation stack: the most lists held at once.
pub const CSG_MAX_STACK: usize = 5;
/// Relative length below which a result interval (or, for `merge`, a gap)
/// is taken to come from coincident faces and removed: about 120 times the
/// largest relative t error measured on any primitive (1e-6 for the sphere,
/// 1.3e-5 for the cone; the grazing superellipsoid's 6e-5 stays inside it).
pub const CSG_EPSILON: f32 = 1.0 / 8192.0;

/// Boundaries one list holds: two per interval.
pub const CSG_SLOTS: usize = 2 * CSG_MAX_INTERVALS;
/// The list the combination is built in before it is cleaned back.
const CSG_SCRATCH: usize = CSG_MAX_STACK;

/// The evaluation stack: `CSG_MAX_STACK` interval lists and a scratch list,
/// stored flat (list `j` holds boundaries `j * CSG_SLOTS..`) so the GPU twin
/// indexes one private array rather than copying lists between functions.
///
/// A list is a sequence of boundaries in increasing t: even ones open an
/// interval, odd ones close it; intervals are disjoint or touching. Each
/// boundary has the primitive that owns it and its tag; an end no surface
/// owns (the ray started inside, or never leaves) has `NO_PRIMITIVE`.
#[derive(Clone, Debug, PartialEq)]
pub struct CsgStack {
    /// Boundaries used in each list.
    pub count: [u32; CSG_MAX_STACK + 1],
    /// Ray parameter of each boundary.
    pub t: [f32; (CSG_MAX_STACK + 1) * CSG_SLOTS],
    /// Primitive owning each boundary.
    pub prim: [u32; (CSG_MAX_STACK + 1) * CSG_SLOTS],
    /// Tag of each boundary.
    pub tag: [u32; (CSG_MAX_STACK + 1) * CSG_SLOTS],
}

impl Default for CsgStack {
    fn default() -> Self {
        Self {
            count: [0; CSG_MAX_STACK + 1],
            t: [0.0; (CSG_MAX_STACK + 1) * CSG_SLOTS],
            prim: [NO_PRIMITIVE; (CSG_MAX_STACK + 1) * CSG_SLOTS],
            tag: [0; (CSG_MAX_STACK + 1) * CSG_SLOTS],
        }
    }
}

impl CsgStack {
    /// Sets list `list` to unowned `(t0, t1)` pairs (tests).
    pub fn set_intervals(&mut self, list: usize, spans: &[(f32, f32)]) {
        self.count[list] = 0;
        for &(t0, t1) in spans {
            csg_push(self, list, t0, NO_PRIMITIVE, 0);
            csg_push(self, list, t1, NO_PRIMITIVE, 0);
        }
    }

    /// The `(t0, t1)` pairs of list `list` (tests).
    pub fn intervals(&self, list: usize) -> Vec<(f32, f32)> {
        let base = list * CSG_SLOTS;
        (0..self.count[list] as usize / 2).map(|k| (self.t[base + 2 * k], self.t[base + 2 * k + 1])).collect()
    }
}

/// Appends a boundary to list `list` (dropped if full: the load-time bound
/// keeps every list within its capacity).
fn csg_push(s: &mut CsgStack, list: usize, t: f32, prim: u32, tag: u32) {
    let k = s.count[list] as usize;
    if k < CSG_SLOTS {
        let i = list * CSG_SLOTS + k;
        s.t[i] = t;
        s.prim[i] = prim;
        s.tag[i] = tag;
        s.count[list] += 1;
    }
}

/// Sets list `list` to the intervals inside leaf primitive `prim`, from its
/// sorted crossings.
pub fn leaf_intervals(s: &mut CsgStack, list: usize, hits: &HitList, prim: u32) {
    s.count[list] = 0;
    let mut inside = false;
    for k in 0..hits.count as usize {
        let t = hits.t[k];
        let tag = hits.tag[k];
        let kind = tag & 3;
        // A leave with nothing open: at the first crossing the ray started
        // inside (open at 0); later, a tangent's repeat, ignored
        if kind == HIT_LEAVE && !inside && k == 0 {
            csg_push(s, list, 0.0, NO_PRIMITIVE, 0);
            inside = true;
        }
        if kind == HIT_LEAVE && inside {
            csg_push(s, list, t, prim, tag);
            inside = false;
        } else if kind == HIT_ENTER && !inside {
            csg_push(s, list, t, prim, tag);
            inside = true;
        }
    }
    // Still inside after the last crossing: the ray never leaves
    if inside {
        csg_push(s, list, T_FAR, NO_PRIMITIVE, 0);
    }
}

/// Whether a point inside `in_a` / `in_b` is inside the result of `op`.
fn csg_inside(op: u32, in_a: bool, in_b: bool) -> bool {
    if op == CSG_INTERSECTION {
        in_a && in_b
    } else if op == CSG_DIFFERENCE {
        in_a && !in_b
    } else {
        in_a || in_b
    }
}

/// Combines lists `a` and `b` by `op` into list `a`: one sweep over their
/// boundaries in t order (on equal t, `a`'s first) into the scratch list,
/// opening a result interval where the point enters the result and closing
/// it where it leaves. A union also splits its interval at every boundary
/// inside it, which keeps the children's inner surfaces; a difference flips
/// the boundaries that come from `b`. Then the result is cleaned back into
/// `a`: slivers thinner than `CSG_EPSILON` of their far end (coincident
/// faces) are dropped and, for `merge`, gaps that thin are closed.
pub fn csg_combine(s: &mut CsgStack, a: usize, b: usize, op: u32) {
    let out = CSG_SCRATCH;
    s.count[out] = 0;
    let na = s.count[a];
    let nb = s.count[b];
    let mut ia = 0u32;
    let mut ib = 0u32;
    let mut inside = false;
    while ia < na || ib < nb {
        // Take the next boundary of either list (a point is inside a list
        // after an even boundary)
        let i_a = a * CSG_SLOTS + ia.min(CSG_LAST_SLOT) as usize;
        let i_b = b * CSG_SLOTS + ib.min(CSG_LAST_SLOT) as usize;
        let from_a = ib >= nb || (ia < na && s.t[i_a] <= s.t[i_b]);
        let i;
        let mut tag;
        if from_a {
            i = i_a;
            tag = s.tag[i];
            ia += 1;
        } else {
            i = i_b;
            tag = s.tag[i];
            if op == CSG_DIFFERENCE {
                tag ^= HIT_FLIP;
            }
            ib += 1;
        }
        let t = s.t[i];
        let prim = s.prim[i];

        // Open, close or (a union's inner surface) split the result
        let now = csg_inside(op, ia % 2 == 1, ib % 2 == 1);
        if now != inside {
            csg_push(s, out, t, prim, tag);
        } else if now && op == CSG_UNION {
            csg_push(s, out, t, prim, tag);
            csg_push(s, out, t, prim, tag);
        }
        inside = now;
    }

    // Clean the result back into a
    s.count[a] = 0;
    let base = out * CSG_SLOTS;
    for k in (0..s.count[out] as usize / 2).map(|k| base + 2 * k) {
        let (t0, t1) = (s.t[k], s.t[k + 1]);
        // Drop a sliver
        if t1 - t0 <= CSG_EPSILON * t1.abs() {
            continue;
        }
        // Close a hairline gap of a merge by moving the last interval's end
        let m = s.count[a] as usize;
        if op == CSG_MERGE && m > 0 && t0 - s.t[a * CSG_SLOTS + m - 1] <= CSG_EPSILON * t0.abs() {
            let last = a * CSG_SLOTS + m - 1;
            s.t[last] = t1;
            s.prim[last] = s.prim[k + 1];
            s.tag[last] = s.tag[k + 1];
            continue;
        }
        let (p0, g0, p1, g1) = (s.prim[k], s.tag[k], s.prim[k + 1], s.tag[k + 1]);
        csg_push(s, a, t0, p0, g0);
        csg_push(s, a, t1, p1, g1);
    }
}

/// The first boundary of list `list` with t > 0 that a surface owns.
pub fn csg_first_boundary(s: &CsgStack, list: usize) -> Hit {
    let base = list * CSG_SLOTS;
    for i in base..base + s.count[list] as usize {
        if s.t[i] > 0.0 && s.prim[i] != NO_PRIMITIVE {
            return Hit { t: s.t[i], prim: s.prim[i], tag: s.tag[i] };
        }
    }
    Hit { t: T_FAR, prim: NO_PRIMITIVE, tag: 0 }
}

/// The last slot of a list, as the WGSL twin clamps to it.
#[expect(clippy::cast_possible_truncation, reason = "CSG_SLOTS is a small constant")]
const CSG_LAST_SLOT: u32 = CSG_SLOTS as u32 - 1;

/// Runs the postfix program of CSG root `root` (see [`program`]) on the
/// stack of interval lists: the nearest surface of the tree along `ray`.
/// `primitives` holds the tree's leaves and `shape_data` its program.
#[expect(
    clippy::cast_possible_truncation,
    reason = "the program's words are whole numbers below 2^24, written as f32 by program::encode"
)]
pub fn intersect_csg(primitives: &[PrimitiveRecord], shape_data: &[Vec4], root: &PrimitiveRecord, ray: &Ray) -> Hit {
    let base = root.data_offset as usize;
    let n = shape_data[base].x as u32;
    let mut s = CsgStack::default();
    let mut sp = 0usize;
    for k in 0..n as usize {
        let ins = shape_data[base + 1 + k];
        let op = ins.x as u32;
        if op == CSG_LEAF {
            // Push the leaf's intervals
            let leaf = ins.y as u32;
            if sp < CSG_MAX_STACK {
                let hits = intersect_primitive(&primitives[leaf as usize], shape_data, ray);
                leaf_intervals(&mut s, sp, &hits, leaf);
                sp += 1;
            }
        } else if sp >= 2 {
            // Combine the two lists on top
            csg_combine(&mut s, sp - 2, sp - 1, op);
            sp -= 1;
        }
    }
    csg_first_boundary(&s, 0)
}

/// A CSG operation as written in a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsgOp {
    /// `union`.
    Union,
    /// `intersection`.
    Intersection,
    /// `difference`.
    Difference,
    /// `merge`.
    Merge,
}

impl CsgOp {
    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            CsgOp::Union => "union",
            CsgOp::Intersection => "intersection",
            CsgOp::Difference => "difference",
            CsgOp::Merge => "merge",
        }
    }

    /// The operation of a scene-file type name.
    pub fn from_name(name: &str) -> Option<CsgOp> {
        [CsgOp::Union, CsgOp::Intersection, CsgOp::Difference, CsgOp::Merge].into_iter().find(|op| op.name() == name)
    }

    /// The program opcode.
    pub fn opcode(self) -> u32 {
        match self {
            CsgOp::Union => CSG_UNION,
            CsgOp::Intersection => CSG_INTERSECTION,
            CsgOp::Difference => CSG_DIFFERENCE,
            CsgOp::Merge => CSG_MERGE,
        }
    }
}

/// Upper bounds on what a subtree produces along any ray, for the load-time
/// capacity check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeBound {
    /// The most intervals in its list.
    pub intervals: u32,
    /// The most distinct boundary positions in its list.
    pub boundaries: u32,
    /// The most lists on the evaluation stack while it is evaluated.
    pub stack: u32,
}

impl TreeBound {
    /// A leaf with at most `intervals` intervals along a line.
    pub fn leaf(intervals: u32) -> Self {
        Self { intervals, boundaries: 2 * intervals, stack: 1 }
    }

    /// The bound of `op` over children with bounds `children` (two or
    /// more), evaluated left to right: each child after the first is
    /// evaluated on top of the running result, then combined with it.
    pub fn node(op: CsgOp, children: &[TreeBound]) -> Self {
        let mut acc = children[0];
        for c in &children[1..] {
            let boundaries = acc.boundaries + c.boundaries;
            let intervals = match op {
                // Every boundary inside the union splits it
                CsgOp::Union => boundaries.saturating_sub(1).max(1),
                CsgOp::Merge => (acc.intervals + c.intervals).min(boundaries / 2),
                // Each result interval is the overlap of one of each
                CsgOp::Intersection => (acc.intervals + c.intervals).saturating_sub(1).max(1),
                // Each subtracted interval splits at most one interval
                CsgOp::Difference => acc.intervals + c.intervals,
            };
            acc = TreeBound { intervals, boundaries: boundaries.min(2 * intervals), stack: acc.stack.max(1 + c.stack) };
        }
        acc
    }
}

/// The most intervals a closed primitive's inside can make along a line:
/// one for convex solids and half-spaces, two for the others (a torus, a
/// hyperboloid, a quadric clipped or not, a superellipsoid with an exponent
/// above 2, whose first four crossings are kept).
pub fn leaf_interval_bound(shape: &Shape) -> u32 {
    (shape.def().csg_intervals)(shape)
}

/// The postfix program of a tree (written by `scene::build`): `(CSG_LEAF,
/// leaf index)` for a leaf; a node's children left to right with `(op, 0)`
/// after each child from the second on. As stored: one vec4 of header (the
/// instruction count), then one vec4 per instruction (opcode, operand), as
/// f32 values (exact below 2^24; no bit casts, which some drivers flush as
/// denormals).
pub mod program {
    use glam::Vec4;

    /// Appends the header and instructions of `ops` to `data`.
    pub fn encode(ops: &[(u32, u32)], data: &mut Vec<Vec4>) {
        data.push(Vec4::new(ops.len() as f32, 0.0, 0.0, 0.0));
        for &(op, operand) in ops {
            data.push(Vec4::new(op as f32, operand as f32, 0.0, 0.0));
        }
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::hit_tag;

    /// `op` over two unowned lists, as pairs.
    fn combine(a: &[(f32, f32)], b: &[(f32, f32)], op: u32) -> Vec<(f32, f32)> {
        let mut s = CsgStack::default();
        s.set_intervals(0, a);
        s.set_intervals(1, b);
        csg_combine(&mut s, 0, 1, op);
        s.intervals(0)
    }

    #[test]
    fn interval_algebra_on_hand_made_lists() {
        let a = [(1.0, 4.0), (6.0, 9.0)];
        let b = [(3.0, 7.0)];
        // Union keeps b's surfaces inside a (touching pieces); merge does not
        assert_eq!(combine(&a, &b, CSG_UNION), vec![(1.0, 3.0), (3.0, 4.0), (4.0, 6.0), (6.0, 7.0), (7.0, 9.0)]);
        assert_eq!(combine(&a, &b, CSG_MERGE), vec![(1.0, 9.0)]);
        assert_eq!(combine(&a, &b, CSG_INTERSECTION), vec![(3.0, 4.0), (6.0, 7.0)]);
        assert_eq!(combine(&a, &b, CSG_DIFFERENCE), vec![(1.0, 3.0), (7.0, 9.0)]);
        assert_eq!(combine(&b, &a, CSG_DIFFERENCE), vec![(4.0, 6.0)]);
        // Empty operands
        for op in [CSG_UNION, CSG_MERGE] {
            assert_eq!(combine(&a, &[], op), a.to_vec());
            assert_eq!(combine(&[], &a, op), a.to_vec());
        }
        assert!(combine(&a, &[], CSG_INTERSECTION).is_empty());
        assert!(combine(&[], &a, CSG_DIFFERENCE).is_empty());
        assert_eq!(combine(&a, &[], CSG_DIFFERENCE), a.to_vec());
        // Touching intervals: a union keeps the shared face, a merge fuses
        let (left, right) = ([(1.0, 2.0)], [(2.0, 3.0)]);
        assert_eq!(combine(&left, &right, CSG_UNION), vec![(1.0, 2.0), (2.0, 3.0)]);
        assert_eq!(combine(&left, &right, CSG_MERGE), vec![(1.0, 3.0)]);
        assert!(combine(&left, &right, CSG_INTERSECTION).is_empty());
        assert_eq!(combine(&left, &right, CSG_DIFFERENCE), vec![(1.0, 2.0)]);
        // A ray that started inside: the interval opens at 0
        assert_eq!(combine(&[(0.0, 5.0)], &b, CSG_DIFFERENCE), vec![(0.0, 3.0)]);
    }

    #[test]
    fn coincident_faces_leave_no_sliver() {
        // A cutter whose entry face matches the base's to within rounding
        let base = [(2.0, 5.0)];
        for cutter_entry in [2.0 - 1e-6, 2.0, 2.0 + 1e-6] {
            assert_eq!(combine(&base, &[(cutter_entry, 3.0)], CSG_DIFFERENCE), vec![(3.0, 5.0)]);
        }
        // Two merged solids sharing a face within rounding fuse
        assert_eq!(combine(&base, &[(5.0 + 1e-6, 7.0)], CSG_MERGE), vec![(2.0, 7.0)]);
    }

    #[test]
    fn owners_and_flips_follow_the_boundaries() {
        let mut s = CsgStack::default();
        let at = |s: &CsgStack, list: usize, k: usize| {
            let i = list * CSG_SLOTS + k;
            (s.t[i], s.prim[i], s.tag[i])
        };
        // Leaf crossings from outside and from inside
        let mut hits = HitList::new();
        hits.insert(2.0, hit_tag(0, HIT_ENTER));
        hits.insert(5.0, hit_tag(1, HIT_LEAVE));
        leaf_intervals(&mut s, 0, &hits, 7);
        assert_eq!((s.count[0], at(&s, 0, 0).1, at(&s, 0, 1)), (2, 7, (5.0, 7, hit_tag(1, HIT_LEAVE))));
        let mut from_inside = HitList::new();
        from_inside.insert(3.0, hit_tag(0, HIT_LEAVE));
        leaf_intervals(&mut s, 1, &from_inside, 9);
        assert_eq!((at(&s, 1, 0).0, at(&s, 1, 0).1, at(&s, 1, 1).0), (0.0, NO_PRIMITIVE, 3.0));
        // b started inside: its first owned boundary is its exit
        assert_eq!(csg_first_boundary(&s, 1).t, 3.0);
        // A half-space entered and never left closes at T_FAR, unowned
        let mut plane = HitList::new();
        plane.insert(4.0, hit_tag(0, HIT_ENTER));
        leaf_intervals(&mut s, 2, &plane, 3);
        assert_eq!(at(&s, 2, 1), (T_FAR, NO_PRIMITIVE, 0));
        assert_eq!(csg_first_boundary(&s, 2), Hit { t: 4.0, prim: 3, tag: hit_tag(0, HIT_ENTER) });
        // The surface cut by the subtracted solid is flipped, once per difference
        csg_combine(&mut s, 0, 1, CSG_DIFFERENCE);
        assert_eq!(s.intervals(0), vec![(3.0, 5.0)]);
        assert_eq!(at(&s, 0, 0), (3.0, 9, hit_tag(0, HIT_LEAVE) ^ HIT_FLIP));
        s.set_intervals(1, &[(0.0, 10.0)]);
        csg_combine(&mut s, 1, 0, CSG_DIFFERENCE);
        assert_eq!(at(&s, 1, 1), (3.0, 9, hit_tag(0, HIT_LEAVE)));
        // Nothing owned ahead: no hit
        assert_eq!(csg_first_boundary(&CsgStack::default(), 0).prim, NO_PRIMITIVE);
    }

    #[test]
    fn tree_bounds_cover_every_combination_seen() {
        // Random lists within each bound, combined, never exceed the bound
        let mut seed = 1u32;
        let mut next = || {
            seed = crate::sampling::pcg_hash(seed);
            seed
        };
        for trial in 0..4000 {
            let mut make = |n: u32| {
                let mut ts: Vec<f32> = (0..2 * n).map(|_| (next() % 64) as f32).collect();
                ts.sort_by(f32::total_cmp);
                ts.dedup();
                ts.chunks_exact(2).map(|c| (c[0], c[1])).collect::<Vec<_>>()
            };
            let a = make(1 + trial as u32 % 4);
            let b = make(1 + (trial as u32 / 4) % 4);
            let op = [CsgOp::Union, CsgOp::Intersection, CsgOp::Difference, CsgOp::Merge][trial % 4];
            let bound = TreeBound::node(op, &[TreeBound::leaf(a.len() as u32), TreeBound::leaf(b.len() as u32)]);
            let out = combine(&a, &b, op.opcode());
            assert!(out.len() as u32 <= bound.intervals, "{op:?} of {a:?} and {b:?} gave {out:?}");
            // Intervals stay sorted and disjoint or touching
            for k in 1..out.len() {
                assert!(out[k].0 >= out[k - 1].1 && out[k].1 > out[k].0);
            }
        }
        // Stack: a node nested in a second child needs one more list
        let leaf = TreeBound::leaf(1);
        let inner = TreeBound::node(CsgOp::Intersection, &[leaf, leaf]);
        assert_eq!(inner.stack, 2);
        assert_eq!(TreeBound::node(CsgOp::Difference, &[leaf, inner]).stack, 3);
        assert_eq!(TreeBound::node(CsgOp::Difference, &[inner, leaf]).stack, 2);
        // Four spheres in a union need 7 intervals; eight need 15
        assert_eq!(TreeBound::node(CsgOp::Union, &[leaf; 4]).intervals, 7);
        assert_eq!(TreeBound::node(CsgOp::Union, &[leaf; 8]).intervals, 15);
    }
}
