//! Camera rays. Twin: `shaders/camera.wgsl`.

use glam::{Vec2, Vec3};

use crate::math::Ray;
use crate::shared::{FrameRecord, PROJECTION_EQUIRECTANGULAR, PROJECTION_FISHEYE, PROJECTION_ORTHOGRAPHIC};

/// The world-space ray through the continuous pixel position `(x, y)`,
/// measured in pixels from the top-left corner of the image, through the
/// lens's centre (see [`camera_sample_ray`]).
pub fn camera_ray(frame: &FrameRecord, x: f32, y: f32) -> Ray {
    camera_sample_ray(frame, x, y, Vec2::ZERO)
}

/// The world-space ray through the continuous pixel position `(x, y)` and
/// the point `lens` of the unit disk on the lens (see
/// `sampling::lens_sample`), by the frame's projection:
/// - pinhole: through the image plane at distance 1, `camera_right` and
///   `camera_up` its half extents; with a lens (`frame.lens.x` its radius)
///   from the lens point towards where the pinhole ray meets the plane in
///   focus, at `frame.lens.y` along the view direction;
/// - orthographic: parallel to the view direction from the point of the
///   image rectangle (`camera_right`, `camera_up` its half extents);
/// - equirectangular: longitude `pi` times across (0 ahead, positive to
///   the right), latitude `pi / 2` times up;
/// - fisheye: an angle off the view direction proportional to the distance
///   from the image centre, `frame.lens.z` at the edge of the circle
///   inscribed in the image; beyond it no ray (a zero direction).
pub fn camera_sample_ray(frame: &FrameRecord, x: f32, y: f32, lens: Vec2) -> Ray {
    // Map the pixel position to [-1, 1] on the image plane, y up
    let ndc_x = 2.0 * x / frame.width as f32 - 1.0;
    let ndc_y = 1.0 - 2.0 * y / frame.height as f32;
    let origin: Vec3 = frame.camera_origin.truncate();
    let forward: Vec3 = frame.camera_forward.truncate();
    let right: Vec3 = frame.camera_right.truncate();
    let up: Vec3 = frame.camera_up.truncate();
    if frame.projection == PROJECTION_ORTHOGRAPHIC {
        return Ray::new(origin + ndc_x * right + ndc_y * up, forward);
    }
    if frame.projection == PROJECTION_EQUIRECTANGULAR {
        let (longitude, latitude) = (ndc_x * std::f32::consts::PI, ndc_y * std::f32::consts::FRAC_PI_2);
        let across = longitude.sin() * right.normalize() + longitude.cos() * forward;
        return Ray::new(origin, (latitude.cos() * across + latitude.sin() * up.normalize()).normalize());
    }
    if frame.projection == PROJECTION_FISHEYE {
        // The circle inscribed in the image: the shorter side spans [-1, 1]
        let side = frame.width.min(frame.height) as f32;
        let a = ndc_x * frame.width as f32 / side;
        let b = ndc_y * frame.height as f32 / side;
        let r = (a * a + b * b).sqrt();
        if r > 1.0 {
            return Ray::new(origin, Vec3::ZERO);
        }
        let angle = r * frame.lens.z;
        let mut off = Vec3::ZERO;
        if r > 0.0 {
            off = (a / r) * right.normalize() + (b / r) * up.normalize();
        }
        return Ray::new(origin, (angle.cos() * forward + angle.sin() * off).normalize());
    }
    let direction = forward + ndc_x * right + ndc_y * up;
    if frame.lens.x > 0.0 {
        // The pinhole ray meets the plane in focus at distance lens.y along forward
        let focus = origin + frame.lens.y * direction;
        let start = origin + frame.lens.x * (lens.x * right.normalize() + lens.y * up.normalize());
        return Ray::new(start, (focus - start).normalize());
    }
    Ray::new(origin, direction.normalize())
}
