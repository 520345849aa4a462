//! The binned-SAH builder (Wald, "On fast Construction of SAH-based Bounding
//! Volume Hierarchies", 2007; pbrt-v4's `BVHAggregate::buildRecursive`).
//!
//! # Algorithm
//! Top down, over a working copy of the items (box and input index):
//! 1. A node over one item is a leaf.
//! 2. Otherwise the items' centroids are binned into [`BvhOptions::bins`]
//!    equal bins along the longest axis of their bounds (or along each of
//!    the three axes with [`BvhOptions::all_axes`]), and every plane between
//!    two bins is scored by the SAH with [`SAH_TRAVERSAL_COST`] and
//!    [`SAH_INTERSECT_COST`]: `C_trav + (A_l N_l + A_r N_r) / A C_isect`.
//!    A node of at most [`SWEEP_MAX_ITEMS`] items is sorted along the axis
//!    instead, and the plane between every two neighbours is scored.
//! 3. The node becomes a leaf when it has at most [`BVH_MAX_LEAF_SIZE`]
//!    items and testing them all (`N C_isect`) costs no more than the best
//!    split; otherwise the items are partitioned in place at the best plane,
//!    left (lower coordinates) first.
//! 4. When every centroid coincides (nothing to bin), or a split would leave
//!    one side empty (non-finite input), or the depth budget below is spent,
//!    the node is split at the median centroid along the longest axis.
//!
//! # Depth guarantee
//! A median split halves the count, so a node at depth `d` over `c` items
//! can always finish with leaves no deeper than `d + ceil(log2 c)`. An SAH
//! split is taken only while `d + 1 + ceil(log2 c) <= BVH_STACK_SIZE`, so
//! that its children can still finish in time; past that the node splits by
//! the median. Every leaf is therefore at depth at most `BVH_STACK_SIZE`
//! (for up to 2^32 items), whatever the input: identical boxes or
//! exponentially spaced ones included.
//!
//! # Node storage and parallelism
//! A subtree over `c` items has at most `2c - 1` nodes. Each subtree is
//! written into its own slice of that size of one scratch array, its root
//! first, its left subtree's slice next and its right subtree's after
//! (`2 c_left - 1` slots further), so the two halves are disjoint slices
//! that [`rayon::join`] builds in parallel above
//! [`PARALLEL_MIN_ITEMS`] items. The scratch array is in depth-first order
//! with gaps; one final walk copies it into the dense depth-first array,
//! renumbering the right-child offsets.
//!
//! # Non-finite input
//! Boxes with NaN coordinates are the caller's bug; they do not panic or
//! hang the builder: the bounds updates never let a NaN win and a NaN
//! centroid goes to bin 0, so such a box lands in some leaf (every item stays
//! reachable) but may not be covered by its bounds. Infinite coordinates
//! leave nothing to bin and fall back to median splits.

use bytemuck::Zeroable;
use glam::Vec3;
use rayon::join;

use super::{
    Aabb, Bvh, BvhNode, BVH_MAX_ITEMS, BVH_MAX_LEAF_SIZE, BVH_STACK_SIZE, SAH_INTERSECT_COST, SAH_TRAVERSAL_COST,
};
use crate::math::{next_down, next_up};

/// Subtrees over more items than this are built with their sibling in
/// parallel; below it the overhead of a task outweighs the work.
pub const PARALLEL_MIN_ITEMS: usize = 4096;

/// Nodes of at most this many items are split by a sweep over their sorted
/// centroids instead of by binning: every plane between two items is scored
/// (the exact SAH), and no bin arrays are cleared, which dominated the time
/// spent in the many small nodes near the leaves.
pub const SWEEP_MAX_ITEMS: usize = 16;

/// The most bins the builder supports per axis.
pub const MAX_BINS: usize = 32;

/// Builder settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhOptions {
    /// Bins per axis, 2..=[`MAX_BINS`] (clamped).
    pub bins: usize,
    /// Bin along all three axes and keep the best plane, instead of only the
    /// longest axis of the centroid bounds.
    pub all_axes: bool,
}

impl Default for BvhOptions {
    /// 16 bins along the longest axis; see the benchmark in this module's
    /// tests for the figures behind the choice.
    fn default() -> Self {
        Self { bins: 16, all_axes: false }
    }
}

/// One item being sorted: its box and its index in the input.
#[derive(Clone, Copy, Debug)]
struct Item {
    min: Vec3,
    max: Vec3,
    index: u32,
}

impl Item {
    fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

/// The bounds of a set of items and of their centroids.
#[derive(Clone, Copy, Debug)]
struct Extent {
    bounds: Aabb,
    centroids: Aabb,
}

impl Extent {
    const EMPTY: Extent = Extent { bounds: Aabb::EMPTY, centroids: Aabb::EMPTY };

    fn add(&mut self, item: &Item) {
        self.bounds.min = vmin(self.bounds.min, item.min);
        self.bounds.max = vmax(self.bounds.max, item.max);
        let c = item.centroid();
        self.centroids.min = vmin(self.centroids.min, c);
        self.centroids.max = vmax(self.centroids.max, c);
    }

    fn of(items: &[Item]) -> Extent {
        let mut e = Extent::EMPTY;
        for item in items {
            e.add(item);
        }
        e
    }
}

/// The componentwise minimum of `acc` and `v`, where a NaN in `v` never
/// wins. Written as a comparison so that it compiles to one `minss` per
/// component (`f32::min` adds NaN blending, which dominated the binning).
#[inline]
fn vmin(acc: Vec3, v: Vec3) -> Vec3 {
    Vec3::new(
        if v.x < acc.x { v.x } else { acc.x },
        if v.y < acc.y { v.y } else { acc.y },
        if v.z < acc.z { v.z } else { acc.z },
    )
}

/// The componentwise maximum of `acc` and `v`, where a NaN in `v` never wins.
#[inline]
fn vmax(acc: Vec3, v: Vec3) -> Vec3 {
    Vec3::new(
        if v.x > acc.x { v.x } else { acc.x },
        if v.y > acc.y { v.y } else { acc.y },
        if v.z > acc.z { v.z } else { acc.z },
    )
}

/// One bin: how many centroids fall in it and the bounds of their boxes.
#[derive(Clone, Copy, Debug)]
struct Bin {
    count: u32,
    bounds: Aabb,
}

const EMPTY_BIN: Bin = Bin { count: 0, bounds: Aabb::EMPTY };

/// Maps a centroid coordinate to its bin: `(c - lo) * scale`, clamped to the
/// last bin (NaN goes to bin 0). The binning and the partition use this
/// same function, so an item is always on the side its bin was counted on.
#[expect(
    clippy::cast_possible_truncation,
    reason = "`as` saturates: NaN and rounding's small negatives go to bin 0, and the min takes the rest to the last bin"
)]
fn bin_of(c: f32, lo: f32, scale: f32, bins: usize) -> usize {
    (((c - lo) * scale) as usize).min(bins - 1)
}

/// `ceil(log2(c))` for `c >= 1`.
fn ceil_log2(c: usize) -> usize {
    (usize::BITS - (c.max(1) - 1).leading_zeros()) as usize
}

/// The node's box rounded one ulp outward (see the module docs of `bvh`).
fn node_bounds(b: &Aabb) -> ([f32; 3], [f32; 3]) {
    (b.min.to_array().map(next_down), b.max.to_array().map(next_up))
}

/// The scratch node of a subtree root: its box, and whether it is a leaf
/// with its first item or an interior node with its split axis and the
/// scratch index of its right child. The dense copy renumbers the latter.
#[expect(clippy::cast_possible_truncation, reason = "count <= BVH_MAX_LEAF_SIZE and axis < 3")]
fn scratch_node(extent: &Extent, offset: u32, count: usize, axis: usize) -> BvhNode {
    let (bounds_min, bounds_max) = node_bounds(&extent.bounds);
    BvhNode { bounds_min, offset, bounds_max, count_axis: ((count as u32) << 2) | axis as u32 }
}

/// The largest axis of a box's extent (0 for an empty or point box).
fn longest_axis(b: &Aabb) -> usize {
    let e = b.max - b.min;
    if e.y > e.x && e.y >= e.z {
        1
    } else if e.z > e.x && e.z > e.y {
        2
    } else {
        0
    }
}

/// Where a split puts its plane.
#[derive(Clone, Copy, Debug)]
enum SplitAt {
    /// Items in bins `< bin` go left (see [`bin_of`]).
    Bin { bin: usize, scale: f32, bins: usize },
    /// With the items sorted by centroid on the axis, the first `mid` go left.
    Sorted { mid: usize },
}

/// The best split found on one axis, and its SAH cost.
#[derive(Clone, Copy, Debug)]
struct Split {
    axis: usize,
    at: SplitAt,
    cost: f32,
}

/// The SAH cost of a split into `nl` items under `area_l` and `nr` under
/// `area_r`, for a node of half area `area`. A node without area (items on
/// a line) weighs each side by its count alone.
fn split_cost(area: f32, area_l: f32, nl: usize, area_r: f32, nr: usize) -> f32 {
    let (nl, nr) = (nl as f32, nr as f32);
    let weighted = if area > 0.0 { (area_l * nl + area_r * nr) / area } else { nl + nr };
    SAH_TRAVERSAL_COST + weighted * SAH_INTERSECT_COST
}

/// Sorts the items by centroid along `axis` (NaN last).
fn sort_on(items: &mut [Item], axis: usize) {
    items.sort_unstable_by(|a, b| a.centroid()[axis].total_cmp(&b.centroid()[axis]));
}

/// Sorts the (at most [`SWEEP_MAX_ITEMS`]) items along `axis` and scores
/// the plane between every two neighbours; `None` when the centroids do not
/// spread along it.
fn best_sweep_on(items: &mut [Item], extent: &Extent, axis: usize) -> Option<Split> {
    let width = extent.centroids.max[axis] - extent.centroids.min[axis];
    // (written so that a NaN width, from NaN input, also returns None)
    let spread = width > 0.0;
    if !spread || items.len() > SWEEP_MAX_ITEMS {
        return None;
    }
    sort_on(items, axis);
    let count = items.len();
    // Sweep from the right for the right-side areas
    let mut right_area = [0.0f32; SWEEP_MAX_ITEMS];
    let mut acc = Aabb::EMPTY;
    for i in (1..count).rev() {
        acc = acc.union(&Aabb::new(items[i].min, items[i].max));
        right_area[i] = acc.half_area();
    }
    // Sweep from the left and score the plane before each item
    let area = extent.bounds.half_area();
    let mut best: Option<Split> = None;
    let mut acc = Aabb::EMPTY;
    for mid in 1..count {
        acc = acc.union(&Aabb::new(items[mid - 1].min, items[mid - 1].max));
        let cost = split_cost(area, acc.half_area(), mid, right_area[mid], count - mid);
        if best.is_none_or(|b| cost < b.cost) {
            best = Some(Split { axis, at: SplitAt::Sorted { mid }, cost });
        }
    }
    best
}

/// Bins the items along `axis` and returns the best plane, or `None` when
/// the centroids do not spread along it.
fn best_split_on(items: &[Item], extent: &Extent, axis: usize, bins: usize) -> Option<Split> {
    let lo = extent.centroids.min[axis];
    let width = extent.centroids.max[axis] - lo;
    let scale = bins as f32 / width;
    if !(width > 0.0 && scale.is_finite()) {
        return None;
    }
    // Count the centroids per bin and grow each bin's bounds, in four
    // interleaved copies of the bins: neighbouring items usually share a
    // bin, and one copy would chain every update through the previous
    // one's store
    let mut copies = [[EMPTY_BIN; MAX_BINS]; 4];
    let add = |copy: &mut [Bin; MAX_BINS], item: &Item| {
        let b = &mut copy[bin_of(item.centroid()[axis], lo, scale, bins)];
        b.count += 1;
        b.bounds.min = vmin(b.bounds.min, item.min);
        b.bounds.max = vmax(b.bounds.max, item.max);
    };
    let mut chunks = items.chunks_exact(4);
    for chunk in &mut chunks {
        for (copy, item) in copies.iter_mut().zip(chunk) {
            add(copy, item);
        }
    }
    for item in chunks.remainder() {
        add(&mut copies[0], item);
    }
    let mut bin = copies[0];
    for copy in &copies[1..] {
        for (b, c) in bin.iter_mut().zip(copy).take(bins) {
            b.count += c.count;
            b.bounds = b.bounds.union(&c.bounds);
        }
    }
    // Sweep from the right for the right-side areas and counts
    let mut right_area = [0.0f32; MAX_BINS];
    let mut right_count = [0u32; MAX_BINS];
    let mut acc = EMPTY_BIN;
    for i in (1..bins).rev() {
        acc.count += bin[i].count;
        acc.bounds = acc.bounds.union(&bin[i].bounds);
        right_area[i] = acc.bounds.half_area();
        right_count[i] = acc.count;
    }
    // Sweep from the left and score the plane before each bin
    let area = extent.bounds.half_area();
    let mut best: Option<Split> = None;
    let mut acc = EMPTY_BIN;
    for i in 1..bins {
        acc.count += bin[i - 1].count;
        acc.bounds = acc.bounds.union(&bin[i - 1].bounds);
        if acc.count == 0 || right_count[i] == 0 {
            continue;
        }
        let cost = split_cost(area, acc.bounds.half_area(), acc.count as usize, right_area[i], right_count[i] as usize);
        if best.is_none_or(|b| cost < b.cost) {
            best = Some(Split { axis, at: SplitAt::Bin { bin: i, scale, bins }, cost });
        }
    }
    best
}

/// Partitions `items` in place so that those satisfying `left` come first;
/// returns how many do, and the extents of both sides.
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> (usize, Extent, Extent) {
    let (mut l, mut r) = (Extent::EMPTY, Extent::EMPTY);
    let mut first_right = 0;
    for i in 0..items.len() {
        if left(&items[i]) {
            l.add(&items[i]);
            items.swap(i, first_right);
            first_right += 1;
        } else {
            r.add(&items[i]);
        }
    }
    (first_right, l, r)
}

/// Builds the subtree over `items` (whose first item has index `first` in
/// the reordered list) into `nodes`, a slice of exactly `2 items.len() - 1`
/// scratch slots, the subtree's root in `nodes[0]`. `base` is the scratch
/// index of `nodes[0]`, for the right-child offsets.
fn build_node(
    items: &mut [Item],
    extent: Extent,
    first: u32,
    nodes: &mut [BvhNode],
    base: u32,
    depth: usize,
    options: &BvhOptions,
) {
    let count = items.len();
    // Make a leaf of a single item
    if count == 1 {
        nodes[0] = scratch_node(&extent, first, 1, 0);
        return;
    }
    // Find the best SAH split, unless the depth budget demands a median split
    let sah_allowed = depth + 1 + ceil_log2(count) <= BVH_STACK_SIZE;
    let longest = longest_axis(&extent.centroids);
    let mut split = None;
    if sah_allowed {
        // Sweep every plane of a small node, bin a large one
        let bins = options.bins.clamp(2, MAX_BINS);
        let best_on = |items: &mut [Item], axis| {
            if count <= SWEEP_MAX_ITEMS {
                best_sweep_on(items, &extent, axis)
            } else {
                best_split_on(items, &extent, axis, bins)
            }
        };
        if options.all_axes {
            for axis in 0..3 {
                if let Some(s) = best_on(items, axis) {
                    if split.is_none_or(|b: Split| s.cost < b.cost) {
                        split = Some(s);
                    }
                }
            }
        } else {
            split = best_on(items, longest);
        }
    }
    // Make a leaf when testing every item costs no more than splitting (or
    // when the depth budget is spent and the items fit in one)
    let leaf_cost = count as f32 * SAH_INTERSECT_COST;
    if count <= BVH_MAX_LEAF_SIZE && (!sah_allowed || split.is_none_or(|s| leaf_cost <= s.cost)) {
        nodes[0] = scratch_node(&extent, first, count, 0);
        return;
    }
    // Partition at the chosen plane, or at the median centroid
    let mut axis = longest;
    let mut sides = None;
    if let Some(s) = split {
        axis = s.axis;
        let (mid, l, r) = match s.at {
            SplitAt::Bin { bin, scale, bins } => {
                let lo = extent.centroids.min[axis];
                partition(items, |it| bin_of(it.centroid()[axis], lo, scale, bins) < bin)
            }
            SplitAt::Sorted { mid } => {
                // Sort again: with all axes the last sweep may have been on another
                sort_on(items, axis);
                (mid, Extent::of(&items[..mid]), Extent::of(&items[mid..]))
            }
        };
        if mid > 0 && mid < count {
            sides = Some((mid, l, r));
        }
    }
    let (mid, left_extent, right_extent) = sides.unwrap_or_else(|| {
        let mid = count / 2;
        items.select_nth_unstable_by(mid, |a, b| a.centroid()[axis].total_cmp(&b.centroid()[axis]));
        (mid, Extent::of(&items[..mid]), Extent::of(&items[mid..]))
    });
    let (left_items, right_items) = items.split_at_mut(mid);
    // Write this node and build the two halves in their disjoint slices
    let right_slot = 2 * mid;
    #[expect(
        clippy::cast_possible_truncation,
        reason = "item and scratch indices are below 2 BVH_MAX_ITEMS - 1 < 2^32 (checked by build_with)"
    )]
    let (right_first, right_base) = (first + mid as u32, base + right_slot as u32);
    nodes[0] = scratch_node(&extent, right_base, 0, axis);
    let (left_nodes, right_nodes) = nodes[1..].split_at_mut(right_slot - 1);
    if count > PARALLEL_MIN_ITEMS {
        join(
            || build_node(left_items, left_extent, first, left_nodes, base + 1, depth + 1, options),
            || build_node(right_items, right_extent, right_first, right_nodes, right_base, depth + 1, options),
        );
    } else {
        build_node(left_items, left_extent, first, left_nodes, base + 1, depth + 1, options);
        build_node(right_items, right_extent, right_first, right_nodes, right_base, depth + 1, options);
    }
}

/// Copies the scratch tree (depth first with gaps) into the dense
/// depth-first array, renumbering each interior node's right child.
fn compact(scratch: &[BvhNode]) -> Vec<BvhNode> {
    let mut nodes = Vec::with_capacity(scratch.len());
    // Pending right children: (scratch index, dense index of their parent)
    let mut pending: Vec<(usize, usize)> = Vec::new();
    let mut next = Some(0usize);
    while let Some(i) = next {
        let node = scratch[i];
        let dense = nodes.len();
        nodes.push(node);
        if node.is_leaf() {
            next = pending.pop().map(|(right, parent)| {
                #[expect(
                    clippy::cast_possible_truncation,
                    reason = "at most 2 BVH_MAX_ITEMS - 1 < 2^32 nodes (checked by build_with)"
                )]
                let offset = nodes.len() as u32;
                nodes[parent].offset = offset;
                right
            });
        } else {
            pending.push((node.offset as usize, dense));
            next = Some(i + 1);
        }
    }
    nodes
}

/// Builds the BVH of `boxes` with [`BvhOptions::default`]. No boxes give an
/// empty BVH; one box gives a single leaf.
pub fn build(boxes: &[Aabb]) -> Bvh {
    build_with(boxes, &BvhOptions::default())
}

/// Builds the BVH of `boxes` with the given options (see the module docs).
///
/// # Panics
/// With more than [`BVH_MAX_ITEMS`] boxes (the nodes and items are indexed
/// by u32); the boxes and the scratch nodes would then take over 150 GiB.
pub fn build_with(boxes: &[Aabb], options: &BvhOptions) -> Bvh {
    if boxes.is_empty() {
        return Bvh::default();
    }
    assert!(boxes.len() <= BVH_MAX_ITEMS, "a BVH holds at most {BVH_MAX_ITEMS} items, not {}", boxes.len());
    #[expect(clippy::cast_possible_truncation, reason = "i < BVH_MAX_ITEMS = 2^31, checked above")]
    let mut items: Vec<Item> =
        boxes.iter().enumerate().map(|(i, b)| Item { min: b.min, max: b.max, index: i as u32 }).collect();
    let extent = Extent::of(&items);
    let mut scratch = vec![BvhNode::zeroed(); 2 * items.len() - 1];
    build_node(&mut items, extent, 0, &mut scratch, 0, 0, options);
    Bvh { nodes: compact(&scratch), order: items.iter().map(|it| it.index).collect() }
}

/// Boxes of the triangles of a tessellated bumpy sphere (a latitude-longitude
/// grid of radius `1 + 0.1 sin 7 theta sin 5 phi`) with about `n` triangles:
/// the input of [`build_benchmark`], shaped like a scanned mesh (small
/// boxes of similar size on a closed surface, thin slivers near the poles).
pub fn bumpy_sphere_boxes(n: usize) -> Vec<Aabb> {
    #[expect(clippy::cast_possible_truncation, reason = "the square root of a usize / 4 fits a usize")]
    let rows = ((n as f64 / 4.0).sqrt().round() as usize).max(2);
    let cols = 2 * rows;
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the storage type; the point is computed in f64")]
    let vertex = |i: usize, j: usize| {
        let theta = std::f64::consts::PI * j as f64 / rows as f64;
        let phi = std::f64::consts::TAU * i as f64 / cols as f64;
        let r = 1.0 + 0.1 * (7.0 * theta).sin() * (5.0 * phi).sin();
        Vec3::new((r * theta.sin() * phi.cos()) as f32, (r * theta.cos()) as f32, (r * theta.sin() * phi.sin()) as f32)
    };
    let mut boxes = Vec::with_capacity(2 * rows * cols);
    for j in 0..rows {
        for i in 0..cols {
            let (a, b, c, d) = (vertex(i, j), vertex(i + 1, j), vertex(i, j + 1), vertex(i + 1, j + 1));
            boxes.push(Aabb::from_points(&[a, b, d]));
            boxes.push(Aabb::from_points(&[a, d, c]));
        }
    }
    boxes
}

/// One line of [`build_benchmark`].
#[derive(Clone, Debug)]
pub struct BenchRow {
    /// The builder settings.
    pub options: BvhOptions,
    /// Input boxes.
    pub boxes: usize,
    /// Best build time of the runs, seconds (wall clock).
    pub seconds: f64,
    /// Processor time (all threads) of that run, seconds, where the system
    /// reports it (Linux): on a shared machine the wall time depends on the
    /// load, this does much less.
    pub cpu_seconds: Option<f64>,
    /// The tree's SAH cost ([`Bvh::sah_cost`]).
    pub sah_cost: f32,
    /// Node count.
    pub nodes: usize,
    /// Deepest leaf.
    pub depth: usize,
}

impl std::fmt::Display for BenchRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "bins={:2} all_axes={:5} boxes={:8} build={:8.2} ms (cpu {:7.1} ms)  {:6.2} Mtri/s  sah={:7.3}  nodes={:8}  depth={:2}",
            self.options.bins,
            self.options.all_axes,
            self.boxes,
            self.seconds * 1e3,
            self.cpu_seconds.map_or(f64::NAN, |c| c * 1e3),
            self.boxes as f64 / self.seconds / 1e6,
            self.sah_cost,
            self.nodes,
            self.depth
        )
    }
}

/// The processor time of this process so far (user + system, all
/// threads), from `/proc/self/stat` in clock ticks of 1/100 s; `None`
/// where that file is missing or unreadable.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name, which may hold spaces
    let mut fields = stat.get(stat.rfind(')')? + 2..)?.split(' ');
    let utime: f64 = fields.nth(11)?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Builds the BVH of [`bumpy_sphere_boxes`] of each size with each option
/// set, keeping the best time of `runs`, and returns the figures.
pub fn build_benchmark(sizes: &[usize], options: &[BvhOptions], runs: usize) -> Vec<BenchRow> {
    let mut rows = Vec::new();
    for &n in sizes {
        let boxes = bumpy_sphere_boxes(n);
        for o in options {
            let (mut best, mut best_cpu) = (f64::INFINITY, None);
            let mut bvh = Bvh::default();
            for _ in 0..runs.max(1) {
                let cpu_start = process_cpu_seconds();
                let start = std::time::Instant::now();
                bvh = build_with(&boxes, o);
                let seconds = start.elapsed().as_secs_f64();
                if seconds < best {
                    best = seconds;
                    best_cpu = cpu_start.zip(process_cpu_seconds()).map(|(a, b)| b - a);
                }
            }
            rows.push(BenchRow {
                options: *o,
                boxes: boxes.len(),
                seconds: best,
                cpu_seconds: best_cpu,
                sah_cost: bvh.sah_cost(),
                nodes: bvh.nodes.len(),
                depth: bvh.depth(),
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::testing::random_boxes;
    use crate::testing::Rng;

    /// Checks every structural invariant of `bvh` over `boxes`.
    fn check_invariants(bvh: &Bvh, boxes: &[Aabb], what: &str) {
        let n = boxes.len();
        // The order is a permutation of the inputs
        let mut seen = vec![false; n];
        assert_eq!(bvh.order.len(), n, "{what}: order length");
        for &j in &bvh.order {
            assert!(!seen[j as usize], "{what}: input {j} twice in the order");
            seen[j as usize] = true;
        }
        if n == 0 {
            assert!(bvh.nodes.is_empty(), "{what}: nodes without boxes");
            return;
        }
        assert!(bvh.nodes.len() < 2 * n, "{what}: {} nodes for {n} boxes", bvh.nodes.len());
        // Walk the tree: every node once, every item once, boxes nested
        let mut node_seen = vec![false; bvh.nodes.len()];
        let mut item_seen = vec![false; n];
        let mut stack = vec![(0usize, 0usize)];
        while let Some((i, depth)) = stack.pop() {
            assert!(!node_seen[i], "{what}: node {i} reached twice");
            node_seen[i] = true;
            assert!(depth <= BVH_STACK_SIZE, "{what}: depth {depth}");
            let node = bvh.nodes[i];
            let b = node.bounds();
            if node.is_leaf() {
                let count = node.count() as usize;
                assert!(count <= BVH_MAX_LEAF_SIZE, "{what}: leaf of {count}");
                for k in node.offset as usize..node.offset as usize + count {
                    assert!(!item_seen[k], "{what}: item {k} in two leaves");
                    item_seen[k] = true;
                    let item = &boxes[bvh.order[k] as usize];
                    assert!(b.contains(item), "{what}: leaf {i} {b:?} misses item {item:?}");
                }
            } else {
                assert!(node.axis() < 3, "{what}: axis {}", node.axis());
                let right = node.offset as usize;
                assert!(right > i + 1 && right < bvh.nodes.len(), "{what}: node {i} right child {right}");
                for child in [i + 1, right] {
                    let c = bvh.nodes[child].bounds();
                    assert!(b.contains(&c), "{what}: node {i} {b:?} misses child {child} {c:?}");
                    stack.push((child, depth + 1));
                }
            }
        }
        assert!(node_seen.iter().all(|&s| s), "{what}: unreachable nodes");
        assert!(item_seen.iter().all(|&s| s), "{what}: unreachable items");
    }

    #[test]
    fn random_scenes_keep_every_invariant() {
        let mut rng = Rng(7);
        for n in [1, 2, 3, 4, 5, 6, 9, 17, 64, 100, 257, 1000, 5000] {
            for clustered in [false, true] {
                let boxes = random_boxes(&mut rng, n, clustered);
                let what = format!("n={n} clustered={clustered}");
                check_invariants(&build(&boxes), &boxes, &what);
                check_invariants(&build_with(&boxes, &BvhOptions { bins: 32, all_axes: true }), &boxes, &what);
            }
        }
    }

    #[test]
    fn empty_and_single_inputs() {
        let bvh = build(&[]);
        assert!(bvh.is_empty() && bvh.order.is_empty());
        assert_eq!((bvh.sah_cost(), bvh.depth()), (0.0, 0));
        let b = Aabb::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 2.0, 5.0));
        let bvh = build(&[b]);
        assert_eq!(bvh.nodes.len(), 1);
        assert_eq!(bvh.order, vec![0]);
        let root = bvh.nodes[0];
        assert!(root.is_leaf() && root.count() == 1 && root.offset == 0);
        assert!(root.bounds().contains(&b));
        assert_eq!(bvh.sah_cost(), 1.0);
    }

    #[test]
    fn node_boxes_lie_strictly_outside_their_items() {
        // One ulp outward on every side, so no item touches a node's face plane
        let boxes = random_boxes(&mut Rng(3), 300, true);
        let bvh = build(&boxes);
        for node in bvh.nodes.iter().filter(|n| n.is_leaf()) {
            let range = node.offset as usize..(node.offset + node.count()) as usize;
            let union = bvh.order[range].iter().fold(Aabb::EMPTY, |u, &j| u.union(&boxes[j as usize]));
            assert!(node.bounds().min.cmplt(union.min).all() && node.bounds().max.cmpgt(union.max).all());
        }
    }

    #[test]
    fn two_separated_boxes_split_and_cost_as_the_sah_says() {
        // Root [0, 11] x [0, 1]^2 (half area 23), two unit leaves (3 each):
        // splitting costs 1 + 6/23 < 2, the cost of one leaf of both
        let boxes = [
            Aabb::new(Vec3::splat(0.0), Vec3::splat(1.0)),
            Aabb::new(Vec3::new(10.0, 0.0, 0.0), Vec3::new(11.0, 1.0, 1.0)),
        ];
        let bvh = build(&boxes);
        assert_eq!(bvh.nodes.len(), 3);
        assert_eq!((bvh.nodes[0].axis(), bvh.nodes[0].offset), (0, 2));
        assert_eq!(bvh.order, vec![0, 1], "the lower box goes left");
        assert_eq!(build(&[boxes[1], boxes[0]]).permute(&["high", "low"]), vec!["low", "high"]);
        assert!((bvh.sah_cost() - (1.0 + 6.0 / 23.0)).abs() < 1e-5, "sah {}", bvh.sah_cost());
        // Overlapping boxes stay in one leaf: a split would cost 1 + 2 > 2
        let same = [boxes[0], Aabb::new(Vec3::splat(0.001), Vec3::splat(1.0))];
        let bvh = build(&same);
        assert_eq!(bvh.nodes.len(), 1);
        assert!((bvh.sah_cost() - 2.0).abs() < 1e-5);
    }

    #[test]
    fn adversarial_inputs_stay_within_the_stack_depth() {
        let unit = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let cases: Vec<(&str, Vec<Aabb>)> = vec![
            ("identical", vec![unit; 3000]),
            // Nested boxes with one centroid: nothing to bin
            ("nested", (0..120).map(|i| Aabb::new(Vec3::splat(-(2f32.powi(i))), Vec3::splat(2f32.powi(i)))).collect()),
            // Exponentially spaced: the SAH peels one box per level
            (
                "exponential",
                (0..200)
                    .map(|i| {
                        let x = 1.5f32.powi(i);
                        Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x * 1.01, 1.0, 1.0))
                    })
                    .collect(),
            ),
            (
                "exponential small",
                (0..5000)
                    .map(|i| {
                        let x = 1.01f32.powi(i);
                        Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1e-3, 1e-3, 1e-3))
                    })
                    .collect(),
            ),
            (
                "tiny spacing",
                (0..2000)
                    .map(|i| {
                        let x = 1.0 + i as f32 * f32::EPSILON;
                        Aabb::new(Vec3::splat(x), Vec3::splat(x))
                    })
                    .collect(),
            ),
        ];
        for (what, boxes) in &cases {
            for all_axes in [false, true] {
                let bvh = build_with(boxes, &BvhOptions { bins: 16, all_axes });
                check_invariants(&bvh, boxes, what);
                assert!(bvh.depth() <= BVH_STACK_SIZE, "{what}: depth {}", bvh.depth());
                if what.starts_with("exponential") {
                    // The SAH peels one box per level here, so the depth budget,
                    // not the input, is what stops it (a median tree would be 6 to 11 deep)
                    assert!(bvh.depth() > 20, "{what}: depth {} is no test of the budget", bvh.depth());
                }
            }
        }
    }

    #[test]
    fn non_finite_boxes_neither_panic_nor_get_lost() {
        let mut boxes = random_boxes(&mut Rng(11), 500, false);
        for i in (0..500).step_by(7) {
            boxes[i].min.y = f32::NAN;
        }
        boxes[3] = Aabb::new(Vec3::splat(f32::NAN), Vec3::splat(f32::NAN));
        boxes[5].max.x = f32::INFINITY;
        boxes[6].min.z = f32::NEG_INFINITY;
        let bvh = build(&boxes);
        // Every item is still in exactly one leaf
        let mut seen = vec![0; boxes.len()];
        for node in bvh.nodes.iter().filter(|n| n.is_leaf()) {
            for k in node.offset..node.offset + node.count() {
                seen[bvh.order[k as usize] as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert!(bvh.depth() <= BVH_STACK_SIZE);
        // All NaN: no centroid to bin
        let bvh = build(&[Aabb::new(Vec3::splat(f32::NAN), Vec3::splat(f32::NAN)); 50]);
        assert_eq!(bvh.order.len(), 50);
    }

    #[test]
    fn sah_builds_beat_median_splits_and_match_across_thread_splits() {
        // The SAH tree of a clustered scene is cheaper than one that splits
        // every node at the median (forced here by exhausting the depth
        // budget is not possible from outside, so compare with 2 bins, a
        // poor but valid SAH)
        let boxes = random_boxes(&mut Rng(5), 20_000, true);
        let good = build(&boxes);
        let coarse = build_with(&boxes, &BvhOptions { bins: 2, all_axes: false });
        assert!(good.sah_cost() < coarse.sah_cost(), "{} vs {}", good.sah_cost(), coarse.sah_cost());
        // The parallel build is deterministic: the same tree every time
        assert_eq!(build(&boxes), good);
        check_invariants(&good, &boxes, "20k clustered");
    }

    #[test]
    #[ignore = "benchmark: cargo test --release --lib bvh:: -- --ignored --nocapture"]
    fn build_benchmark_figures() {
        let options = [
            BvhOptions { bins: 16, all_axes: false },
            BvhOptions { bins: 32, all_axes: false },
            BvhOptions { bins: 16, all_axes: true },
        ];
        for row in build_benchmark(&[1_000, 10_000, 100_000, 1_000_000], &options, 3) {
            println!("FIGURE bvh build: {row}");
        }
    }
}
