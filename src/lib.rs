//! glint: a Whitted-style ray tracer whose renderer runs as WGSL compute
//! shaders through wgpu, with a CPU reference path in Rust that implements
//! the same algorithm function for function.
//!
//! The pipeline is: a scene file ([`scene::format`]) is deserialised with
//! source spans, validated into a [`scene::Scene`] ([`scene::validate`]),
//! built once into the flat records both renderers read ([`scene::build`],
//! records defined in [`shared`]), and rendered frame by frame either by
//! [`cpu`] or by [`gpu`], which never import each other; both return an [`image::Image`] of linear
//! radiance that [`image`] encodes to sRGB PNG and [`compare`] measures.

pub mod bench;
pub mod bvh;
pub mod compare;
pub mod cpu;
pub mod csg;
pub mod error;
pub mod gpu;
pub mod image;
pub mod math;
pub mod mesh;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shapes;
pub mod shared;
#[doc(hidden)]
pub mod testing;
pub mod texture;
pub mod viewer;

pub use error::Error;
