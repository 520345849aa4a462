//! Camera rays. Twin: `shaders/camera.wgsl`.

use glam::Vec3;

use crate::math::Ray;
use crate::shared::FrameRecord;

/// The world-space ray through the continuous pixel position `(x, y)`,
/// measured in pixels from the top-left corner of the image.
pub fn camera_ray(frame: &FrameRecord, x: f32, y: f32) -> Ray {
    // Map the pixel position to [-1, 1] on the image plane, y up
    let ndc_x = 2.0 * x / frame.width as f32 - 1.0;
    let ndc_y = 1.0 - 2.0 * y / frame.height as f32;
    let forward: Vec3 = frame.camera_forward.truncate();
    let right: Vec3 = frame.camera_right.truncate();
    let up: Vec3 = frame.camera_up.truncate();
    let direction = forward + ndc_x * right + ndc_y * up;
    Ray::new(frame.camera_origin.truncate(), direction.normalize())
}
