//! Intersects a batch of world-space rays with the scene: the nearest hit
//! and its surface record, per ray. Twin: `shaders/ray_batch.wgsl`. The
//! tests use it to compare the two paths ray by ray.

use glam::Vec4;

use super::intersect::{closest_hit, surface_at};
use crate::math::{Ray, T_FAR};
use crate::scene::build::SceneData;
use crate::shared::{BatchHitRecord, NO_PRIMITIVE};

/// The nearest hit of each ray.
pub fn intersect_rays(data: &SceneData, rays: &[Ray]) -> Vec<BatchHitRecord> {
    rays.iter()
        .map(|ray| {
            // Find the nearest hit, then its surface record
            let hit = closest_hit(data, ray, T_FAR);
            let mut out =
                BatchHitRecord { t: hit.t, prim: hit.prim, tag: hit.tag, _pad: 0, p: Vec4::ZERO, n: Vec4::ZERO };
            if hit.prim != NO_PRIMITIVE {
                let surf = surface_at(data, &data.primitives[hit.prim as usize], ray, hit.t, hit.tag);
                out.p = surf.p.extend(0.0);
                out.n = surf.n.extend(0.0);
            }
            out
        })
        .collect()
}
