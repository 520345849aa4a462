//! The window's input: which mouse buttons and fly keys are held, where the
//! cursor is, and how window events turn into camera motions.
//!
//! [`Input`] owns the [`Controller`] (the motions themselves are pure math
//! in [`super::camera`]) and decides what the frame loop needs from the
//! camera: whether it is still moving (the last motion less than [`SETTLE`]
//! ago), whether it changed since the sums were last reset, and whether
//! there is work for another frame. Keys that ask for more than the camera
//! (quit, save the image) come back as a [`Command`]. With `--frames` or
//! `--simulate-motion` the camera is fixed and mouse and fly input are
//! ignored.

use std::time::{Duration, Instant};

use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::{KeyCode, PhysicalKey};

use crate::scene::Camera;

use super::camera::{Controller, FlyKeys};
use super::KEY_HELP;

/// The camera counts as moving until it has been still this long: a pass
/// does not start between two mouse events of one drag.
const SETTLE: Duration = Duration::from_millis(120);

/// What a key asks of the viewer beyond the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Command {
    /// Close the window (Esc).
    Quit,
    /// Save the image under a new name (P).
    Save,
    /// Frame the scene's bounded objects from the current direction (F).
    Frame,
}

/// Which mouse buttons are held.
#[derive(Default)]
struct Buttons {
    left: bool,
    pan: bool,
}

/// Which fly keys are held (W, S, A, D, Q, E).
#[derive(Default)]
struct Held([bool; 6]);

impl Held {
    fn fly_keys(&self) -> FlyKeys {
        let axis = |plus: bool, minus: bool| plus as i8 - minus as i8;
        let k = &self.0;
        FlyKeys { forward: axis(k[0], k[1]), right: axis(k[3], k[2]), up: axis(k[5], k[4]) }
    }
}

/// The input state and the camera it moves.
pub(super) struct Input {
    /// The current camera and the fly motion.
    pub(super) controller: Controller,
    /// Input is ignored (`--frames`, `--simulate-motion`).
    fixed_camera: bool,
    buttons: Buttons,
    held: Held,
    cursor: Option<(f64, f64)>,
    last_motion: Option<Instant>,
    /// The camera changed since the frame's camera was last set.
    pub(super) camera_dirty: bool,
}

impl Input {
    /// Nothing held, at the scene's camera `home`.
    pub(super) fn new(home: Camera, fixed_camera: bool) -> Self {
        Self {
            controller: Controller::new(home),
            fixed_camera,
            buttons: Buttons::default(),
            held: Held::default(),
            cursor: None,
            last_motion: None,
            camera_dirty: false,
        }
    }

    /// Whether the camera needs another frame now.
    pub(super) fn busy(&self, now: Instant) -> bool {
        self.moving(now) || self.controller.flying() || self.camera_dirty
    }

    /// Whether the camera moved less than [`SETTLE`] ago.
    pub(super) fn moving(&self, now: Instant) -> bool {
        self.last_motion.is_some_and(|t| now.duration_since(t) < SETTLE)
    }

    /// Records that the camera moved.
    pub(super) fn camera_moved(&mut self) {
        self.camera_dirty = true;
        self.last_motion = Some(Instant::now());
    }

    /// Applies an input event to the held state and the camera, in a
    /// window `height` pixels high; returns what a key asks beyond that.
    pub(super) fn handle(&mut self, event: WindowEvent, height: u32) -> Option<Command> {
        match event {
            WindowEvent::Focused(false) => {
                self.held = Held::default();
                self.buttons = Buttons::default();
                self.controller.keys = FlyKeys::default();
            }
            WindowEvent::KeyboardInput { event, .. } => return self.key(event),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.buttons.left = down,
                    MouseButton::Right | MouseButton::Middle => self.buttons.pan = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let Some((px, py)) = self.cursor {
                    let (dx, dy) = (x - px, y - py);
                    if !self.fixed_camera && (dx != 0.0 || dy != 0.0) {
                        if self.buttons.left {
                            self.controller.drag_orbit(dx, dy);
                            self.camera_moved();
                        } else if self.buttons.pan {
                            self.controller.drag_pan(dx, dy, height as f64);
                            self.camera_moved();
                        }
                    }
                }
                self.cursor = Some((x, y));
            }
            WindowEvent::CursorLeft { .. } => self.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    // Trackpads: about 40 pixels per notch
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                if !self.fixed_camera && notches != 0.0 {
                    self.controller.wheel(notches);
                    self.camera_moved();
                }
            }
            _ => {}
        }
        None
    }

    fn key(&mut self, event: KeyEvent) -> Option<Command> {
        let PhysicalKey::Code(code) = event.physical_key else { return None };
        let down = event.state == ElementState::Pressed;
        let fly = [KeyCode::KeyW, KeyCode::KeyS, KeyCode::KeyA, KeyCode::KeyD, KeyCode::KeyQ, KeyCode::KeyE];
        if let Some(i) = fly.iter().position(|&k| k == code) {
            if !self.fixed_camera {
                self.held.0[i] = down;
                self.controller.keys = self.held.fly_keys();
            }
            return None;
        }
        if !down || event.repeat {
            return None;
        }
        match code {
            KeyCode::Escape => return Some(Command::Quit),
            KeyCode::KeyH => println!("{KEY_HELP}"),
            KeyCode::KeyR if !self.fixed_camera => {
                self.controller.reset();
                self.camera_moved();
            }
            KeyCode::KeyP => return Some(Command::Save),
            KeyCode::KeyF if !self.fixed_camera => {
                self.camera_moved();
                return Some(Command::Frame);
            }
            _ => {}
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fly_keys_combine_opposites() {
        let mut held = Held::default();
        held.0[0] = true; // W
        held.0[3] = true; // D
        assert_eq!(held.fly_keys(), FlyKeys { forward: 1, right: 1, up: 0 });
        held.0[1] = true; // S cancels W
        held.0[4] = true; // Q
        assert_eq!(held.fly_keys(), FlyKeys { forward: 0, right: 1, up: -1 });
    }
}
