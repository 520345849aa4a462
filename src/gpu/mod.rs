//! The GPU renderer: WGSL compute shaders driven through wgpu.
//!
//! [`context`] acquires an adapter and device (only the binary and test
//! set-up call it); [`renderer::GpuRenderer`] builds the pipeline once for a
//! `&wgpu::Device` and renders [`SceneData`](crate::scene::build::SceneData)
//! in tiles (the records it uploads are defined in [`crate::shared`]);
//! [`shader`] assembles the program.

pub mod bindings;
pub mod context;
pub mod ray_batch;
pub mod renderer;
pub mod shader;

#[cfg(test)]
mod bvh_tests;
