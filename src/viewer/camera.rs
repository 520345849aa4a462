//! The viewer's camera controller: pure math on [`Camera`] values, so every
//! motion is testable without a window.
//!
//! The camera is the scene's pinhole camera (eye `position`, target
//! `look_at`, `up`). Motions:
//! - [`orbit`]: the eye turns about the target (yaw about `up`, pitch about
//!   the image's right axis); the distance to the target is kept and the
//!   pitch stops short of the poles, so the view never flips.
//! - [`pan`]: eye and target move together in the image plane, scaled so a
//!   drag across the window's height moves the target by the height of the
//!   view at the target's distance (the point under the cursor follows it).
//! - [`zoom`]: the eye moves along the view direction by a factor of the
//!   distance, which can approach the target but never reach or cross it.
//! - [`fly`]: eye and target move together along the camera's own axes.
//!
//! [`Controller`] turns input state into these motions: mouse motion is
//! applied as it arrives (pixels are already independent of frame rate);
//! the fly keys set a target velocity that the actual velocity follows with
//! an exponential ease of fixed time constant, integrated exactly over each
//! frame's elapsed time, so motion is smooth and the same at any frame rate.

use glam::DVec3;

use crate::scene::model::frame_camera;
use crate::scene::Camera;

/// Radians of orbit per pixel of mouse drag.
pub const ORBIT_RADIANS_PER_PIXEL: f64 = 0.005;
/// Factor of the distance to the target moved per wheel notch.
pub const ZOOM_PER_NOTCH: f64 = 0.1;
/// Closest the eye comes to the target, as a fraction of the scene camera's
/// distance to its target.
pub const MIN_DISTANCE_FRACTION: f64 = 1e-3;
/// Fly speed, in scene camera distances (eye to target) per second.
pub const FLY_DISTANCES_PER_SECOND: f64 = 0.5;
/// Time constant of the fly velocity's ease, in seconds.
pub const FLY_EASE_SECONDS: f64 = 0.08;
/// Longest time step of the fly motion, in seconds: the first frame after
/// the viewer idled (converged, waiting for input) comes long after the one
/// before, and must not fly for the whole idle time.
pub const MAX_STEP_SECONDS: f64 = 0.1;
/// Closest the orbit comes to the up axis (radians), so the basis stays
/// defined and the view never flips over the pole.
const POLE_MARGIN: f64 = 0.01;

/// The eye's distance to the target.
pub fn distance(cam: &Camera) -> f64 {
    (cam.position - cam.look_at).length()
}

/// The camera's orthonormal basis: right, up (in the image plane) and
/// forward (towards the target), as `set_camera` derives it.
pub fn basis(cam: &Camera) -> (DVec3, DVec3, DVec3) {
    let forward = (cam.look_at - cam.position).normalize();
    let right = forward.cross(cam.up).normalize();
    let up = right.cross(forward);
    (right, up, forward)
}

/// Turns the eye about the target by `yaw` radians about the camera's up
/// vector and `pitch` radians about its right axis (positive pitch lifts
/// the eye). The distance to the target is unchanged.
pub fn orbit(cam: &Camera, yaw: f64, pitch: f64) -> Camera {
    let up = cam.up.normalize();
    let offset = cam.position - cam.look_at;
    let dist = offset.length();

    // Yaw about the up axis
    let offset = glam::DQuat::from_axis_angle(up, -yaw) * offset;

    // Pitch about the right axis, clamped short of the poles
    let polar = (offset.dot(up) / dist).clamp(-1.0, 1.0).acos();
    let new_polar = (polar - pitch).clamp(POLE_MARGIN, std::f64::consts::PI - POLE_MARGIN);
    let right = up.cross(offset).normalize_or_zero();
    let offset =
        if right == DVec3::ZERO { offset } else { glam::DQuat::from_axis_angle(right, new_polar - polar) * offset };

    // Restore the exact distance (rotations keep it up to rounding)
    let offset = offset.normalize() * dist;
    Camera { position: cam.look_at + offset, ..*cam }
}

/// Moves eye and target together by `dx`, `dy` fractions of the view's
/// height at the target (positive `dx` moves the view right, positive `dy`
/// up), so the scene slides the other way.
pub fn pan(cam: &Camera, dx: f64, dy: f64) -> Camera {
    let (right, up, _) = basis(cam);
    let view_height = 2.0 * distance(cam) * (cam.fov_deg.to_radians() * 0.5).tan();
    let delta = (right * dx + up * dy) * view_height;
    Camera { position: cam.position + delta, look_at: cam.look_at + delta, ..*cam }
}

/// Moves the eye towards the target (positive `notches`) or away from it,
/// scaling the distance by `(1 - ZOOM_PER_NOTCH)` per notch, and never
/// closer than `min_distance`.
pub fn zoom(cam: &Camera, notches: f64, min_distance: f64) -> Camera {
    let (_, _, forward) = basis(cam);
    let dist = distance(cam);
    let new_dist = (dist * (1.0 - ZOOM_PER_NOTCH).powf(notches)).max(min_distance.min(dist));
    Camera { position: cam.look_at - forward * new_dist, ..*cam }
}

/// Moves eye and target together by `local` in the camera's own axes
/// (x right, y up, z forward), in scene units.
pub fn fly(cam: &Camera, local: DVec3) -> Camera {
    let (right, up, forward) = basis(cam);
    let delta = right * local.x + up * local.y + forward * local.z;
    Camera { position: cam.position + delta, look_at: cam.look_at + delta, ..*cam }
}

/// Which fly directions are held: each axis is -1, 0 or 1 (x right, y up,
/// z forward).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlyKeys {
    /// D minus A.
    pub right: i8,
    /// E minus Q.
    pub up: i8,
    /// W minus S.
    pub forward: i8,
}

/// Input state and the current camera.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The current camera.
    pub camera: Camera,
    /// The scene's camera, which [`Controller::reset`] returns to.
    pub home: Camera,
    /// Fly keys held.
    pub keys: FlyKeys,
    velocity: DVec3,
}

impl Controller {
    /// A controller at the scene's camera.
    pub fn new(home: Camera) -> Self {
        Self { camera: home, home, keys: FlyKeys::default(), velocity: DVec3::ZERO }
    }

    /// Back to the scene's camera, at rest.
    pub fn reset(&mut self) {
        self.camera = self.home;
        self.velocity = DVec3::ZERO;
    }

    /// A new scene camera (after a reload): the view follows it when the
    /// user had not moved away from the old one, and otherwise stays where
    /// the user put it.
    pub fn set_home(&mut self, home: Camera) {
        if self.camera == self.home {
            self.camera = home;
        }
        self.home = home;
    }

    /// Frames the sphere of centre `centre` and radius `radius` from the
    /// current view direction, in an image of `aspect` (width / height), as
    /// a model scene's camera is framed (`scene::model::frame_camera`); at rest.
    pub fn frame(&mut self, centre: DVec3, radius: f64, aspect: f64) {
        let toward = self.camera.position - self.camera.look_at;
        let (position, look_at) = frame_camera(centre, radius, toward, self.camera.fov_deg, aspect);
        self.camera = Camera { position, look_at, ..self.camera };
        self.velocity = DVec3::ZERO;
    }

    fn min_distance(&self) -> f64 {
        distance(&self.home) * MIN_DISTANCE_FRACTION
    }

    /// Orbits by a mouse drag of `dx`, `dy` pixels.
    pub fn drag_orbit(&mut self, dx: f64, dy: f64) {
        self.camera = orbit(&self.camera, dx * ORBIT_RADIANS_PER_PIXEL, dy * ORBIT_RADIANS_PER_PIXEL);
    }

    /// Pans by a mouse drag of `dx`, `dy` pixels in a window `height`
    /// pixels high: the scene follows the cursor.
    pub fn drag_pan(&mut self, dx: f64, dy: f64, height: f64) {
        let h = height.max(1.0);
        self.camera = pan(&self.camera, -dx / h, dy / h);
    }

    /// Zooms by `notches` wheel notches (positive: closer).
    pub fn wheel(&mut self, notches: f64) {
        self.camera = zoom(&self.camera, notches, self.min_distance());
    }

    /// Whether the fly motion is still going (keys held or easing out).
    pub fn flying(&self) -> bool {
        self.keys != FlyKeys::default() || self.velocity.length() > 1e-6 * distance(&self.home).max(1e-9)
    }

    /// Advances the fly motion by `dt` seconds (at most
    /// [`MAX_STEP_SECONDS`]); returns whether the camera moved.
    pub fn update(&mut self, dt: f64) -> bool {
        let dt = dt.clamp(0.0, MAX_STEP_SECONDS);
        if !self.flying() {
            self.velocity = DVec3::ZERO;
            return false;
        }
        let speed = FLY_DISTANCES_PER_SECOND * distance(&self.home);
        let k = self.keys;
        let wanted = DVec3::new(k.right as f64, k.up as f64, k.forward as f64) * speed;
        // Ease the velocity towards the wanted one, integrated in closed
        // form (v = wanted + (v0 - wanted) e^(-t/tau)), so ten short steps
        // and one long step end at the same place
        let decay = (-dt / FLY_EASE_SECONDS).exp();
        let displacement = wanted * dt + (self.velocity - wanted) * FLY_EASE_SECONDS * (1.0 - decay);
        self.velocity = wanted + (self.velocity - wanted) * decay;
        self.camera = fly(&self.camera, displacement);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            position: DVec3::new(1.0, 2.0, 6.0),
            look_at: DVec3::new(0.5, 0.0, -1.0),
            up: DVec3::Y,
            fov_deg: 45.0,
            width: 64,
            height: 48,
            projection: crate::scene::Projection::Pinhole,
            aperture: 0.0,
            focal_distance: None,
        }
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-9
    }

    #[test]
    fn orbit_keeps_the_distance_and_the_target() {
        let c = cam();
        let d = distance(&c);
        let mut o = c;
        for i in 0..200 {
            o = orbit(&o, 0.37 * (i as f64).sin(), 0.21 * (i as f64 * 0.7).cos());
            assert!((distance(&o) - d).abs() < 1e-9 * d, "step {i}: {} vs {d}", distance(&o));
            assert_eq!(o.look_at, c.look_at);
        }
        assert!(!close(o.position, c.position), "orbit must move the eye");
    }

    #[test]
    fn orbit_yaw_turns_about_up_and_pitch_stops_at_the_pole() {
        let c = cam();
        let o = orbit(&c, std::f64::consts::FRAC_PI_2, 0.0);
        // Yaw leaves the height above the target alone
        assert!(((o.position - o.look_at).y - (c.position - c.look_at).y).abs() < 1e-9);
        // A full turn comes back
        let full = orbit(&c, 2.0 * std::f64::consts::PI, 0.0);
        assert!(close(full.position, c.position));
        // Pitching far past the pole stops just short of it, never flips
        let top = orbit(&c, 0.0, 10.0);
        let dir = (top.position - top.look_at).normalize();
        assert!(dir.y > 0.99 && dir.y < 1.0, "{dir}");
        let (_, up, _) = basis(&top);
        assert!(up.is_finite());
    }

    #[test]
    fn pan_moves_eye_and_target_together_in_the_image_plane() {
        let c = cam();
        let p = pan(&c, 0.25, -0.5);
        let de = p.position - c.position;
        let dt = p.look_at - c.look_at;
        assert!(close(de, dt));
        let (_, _, forward) = basis(&c);
        assert!(de.dot(forward).abs() < 1e-9, "pan must stay in the image plane");
        assert!(de.length() > 0.1);
        assert!(close(basis(&p).2, forward), "pan must not turn the view");
    }

    #[test]
    fn zoom_approaches_but_never_crosses_the_target() {
        let c = cam();
        let (_, _, forward) = basis(&c);
        let min = 1e-3;
        let mut z = c;
        for _ in 0..1000 {
            z = zoom(&z, 3.0, min);
            let d = distance(&z);
            assert!(d >= min * (1.0 - 1e-9), "{d}");
            // Still in front: the target is ahead of the eye
            assert!((z.look_at - z.position).dot(forward) > 0.0);
        }
        assert!((distance(&z) - min).abs() < 1e-9);
        let out = zoom(&c, -2.0, min);
        assert!(distance(&out) > distance(&c));
        assert_eq!(out.look_at, c.look_at);
    }

    #[test]
    fn fly_is_frame_rate_independent() {
        // The same second of holding W, in 10 frames and in 1000
        let run = |frames: u32| {
            let mut k = Controller::new(cam());
            k.keys.forward = 1;
            for _ in 0..frames {
                k.update(1.0 / frames as f64);
            }
            k.camera
        };
        let (a, b) = (run(10), run(1000));
        assert!((a.position - b.position).length() < 1e-9, "{} vs {}", a.position, b.position);
        let moved = (a.position - cam().position).length();
        assert!(moved > 0.5 * FLY_DISTANCES_PER_SECOND * distance(&cam()), "{moved}");
        // Flying moves the target with the eye
        assert!(close(a.position - cam().position, a.look_at - cam().look_at));
    }

    #[test]
    fn a_long_gap_between_frames_is_one_short_step() {
        let step = |dt: f64| {
            let mut k = Controller::new(cam());
            k.keys.forward = 1;
            k.update(dt);
            (k.camera.position - cam().position).length()
        };
        assert!(step(0.05) < step(0.1));
        assert_eq!(step(3.0), step(MAX_STEP_SECONDS));
    }

    #[test]
    fn fly_eases_out_and_reset_returns_home() {
        let mut k = Controller::new(cam());
        k.keys.right = 1;
        k.update(0.5);
        k.keys = FlyKeys::default();
        let mut frames = 0;
        while k.update(1.0 / 60.0) {
            frames += 1;
            assert!(frames < 600, "the ease must come to rest");
        }
        assert!(frames > 1, "motion should ease out, not stop dead");
        assert!(!k.flying());
        k.reset();
        assert_eq!(k.camera, cam());
    }

    #[test]
    fn a_new_home_is_followed_only_when_the_user_has_not_moved() {
        let mut k = Controller::new(cam());
        let other = Camera { position: DVec3::new(0.0, 0.0, 9.0), ..cam() };
        k.set_home(other);
        assert_eq!(k.camera, other);
        k.drag_orbit(40.0, 0.0);
        let moved = k.camera;
        k.set_home(cam());
        assert_eq!(k.camera, moved);
        assert_eq!(k.home, cam());
    }
}
