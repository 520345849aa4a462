//! scene_hit: the nearest hit of a ray before t_max among all the scene's
//! primitives, or with `any` the first hit found (twin of
//! cpu::intersect::scene_hit). Filled by `dispatch` in src/gpu/shader.rs:
//! {{kind_loops}} is one kind_loop.wgsl per kind the scene holds, in the
//! order of the kind tags (the CPU's order). trace_ray calls it from one
//! place for path and shadow rays alike, and each kind's loop tests its
//! primitives at one place, BVH leaves and unbounded ones alike: a driver
//! that inlines every call (lavapipe) then compiles each kind's
//! intersection code once. One traversal stack serves all the kinds' walks:
//! WGSL zeroes every function variable, and lavapipe pays for each one.
fn scene_hit(ray: Ray, t_max: f32, any: bool) -> Hit {
    var best = Hit(t_max, NO_PRIMITIVE, 0u);
    let q = ray_box_query(ray.origin, ray.direction);
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    {{kind_loops}}
    return best;
}
