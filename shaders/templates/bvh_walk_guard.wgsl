//! The guard that skips a walk in bvh_walk.wgsl (for a kind whose
//! primitives are all unbounded). Filled by `bvh_walk` in
//! src/gpu/shader.rs: {{guard}} is the condition.
if {{guard}} {
    break;
}
