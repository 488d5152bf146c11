//! The viewer's camera as the user moves it (`view.rs`): orbit about the target, look
//! around and fly, zoom, never over the pole.

use glam::{Quat, Vec3};

/// The camera as the user moves it: eye and target, the scene's up.
pub(crate) struct CameraState {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub fov_deg: f32,
}

impl CameraState {
    /// Turns the eye about the target: `dx` about the up axis, `dy` about the right one.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let offset = self.eye - self.target;
        let right = offset.cross(self.up).normalize_or_zero();
        let turn =
            Quat::from_axis_angle(self.up.normalize(), -dx) * Quat::from_axis_angle(right, dy);
        let turned = turn * offset;
        // Never over the pole: the view would flip.
        if turned.normalize().dot(self.up.normalize()).abs() < 0.99 {
            self.eye = self.target + turned;
        }
    }

    /// Turns the target about the eye (fly mode's mouse).
    pub fn look(&mut self, dx: f32, dy: f32) {
        let view = self.target - self.eye;
        let right = view.cross(self.up).normalize_or_zero();
        let turned = Quat::from_axis_angle(self.up.normalize(), -dx)
            * Quat::from_axis_angle(right, -dy)
            * view;
        if turned.normalize().dot(self.up.normalize()).abs() < 0.99 {
            self.target = self.eye + turned;
        }
    }

    /// Moves eye and target together: `forward`, `right` and `up` in view lengths.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32) {
        let view = self.target - self.eye;
        let step = view.length() * 0.05;
        let f = view.normalize();
        let r = f.cross(self.up).normalize_or_zero();
        let d = (f * forward + r * right + self.up.normalize() * up) * step;
        self.eye += d;
        self.target += d;
    }

    /// Moves the eye toward the target by a tenth of their distance a step (away for
    /// negative steps), never onto it.
    pub fn zoom(&mut self, steps: f32) {
        let offset = (self.eye - self.target) * 0.9f32.powf(steps);
        if offset.length() > 1e-3 {
            self.eye = self.target + offset;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> CameraState {
        CameraState {
            eye: Vec3::new(0.0, 0.0, 3.9),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 40.0,
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_stops_short_of_the_pole() {
        let mut c = camera();
        c.orbit(0.5, 0.2);
        assert!((c.eye.length() - 3.9).abs() < 1e-4, "{:?}", c.eye);
        assert_eq!(c.target, Vec3::ZERO);
        assert!(
            c.eye.x.abs() > 0.1 && c.eye.y.abs() > 0.1,
            "turned both ways: {:?}",
            c.eye
        );
        for _ in 0..100 {
            c.orbit(0.0, 0.2);
        }
        let toward_up = (c.eye - c.target).normalize().dot(Vec3::Y).abs();
        assert!(toward_up < 0.99, "over the pole: {toward_up}");
    }

    #[test]
    fn fly_moves_eye_and_target_together_and_zoom_only_the_eye() {
        let mut c = camera();
        c.fly(1.0, 0.0, 0.0);
        assert!(c.eye.z < 3.9 && c.target.z < 0.0);
        assert!(((c.eye - c.target).length() - 3.9).abs() < 1e-4);
        let target = c.target;
        c.zoom(1.0);
        assert_eq!(c.target, target);
        assert!(((c.eye - c.target).length() - 3.9 * 0.9).abs() < 1e-4);
        let eye = c.eye;
        c.look(0.3, 0.0);
        assert_eq!(c.eye, eye, "looking around turns the target about the eye");
    }
}
