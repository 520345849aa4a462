//! One shape kind's part of closest_hit.wgsl and any_hit.wgsl: the walk of
//! the kind's BVH over its bounded primitives, step for step as
//! bvh::traverse, then a loop over its unbounded ones. Filled by `dispatch`
//! in src/gpu/shader.rs once per kind the scene holds: {{start}},
//! {{bounded}}, {{end}} and {{root}} read the kind's entries in the scene
//! record (its first primitive, its first unbounded one, the end of its
//! range, the root node of its BVH); {{walk}} is bvh_walk.wgsl, each leaf
//! item tested by kind_test.wgsl, or nothing for a kind without a BVH;
//! {{test}} is kind_test.wgsl for primitive `i`.
{
    let start = {{start}};
    let bounded = {{bounded}};
    let end = {{end}};
    let root = {{root}};
    stack_len = 0u;
    current = 0u;
    {{walk}}
    for (var i = bounded; i < end; i++) {
        {{test}}
    }
}
