//! Transform lists and the matrices derived from them, in f64.
//!
//! A list `[a, b, c]` applies `a` to the object first, then `b`, then `c`
//! (as POV-Ray and most modelling tools read them), so
//! `world_from_object = C * B * A`. Rotations are right-handed, in degrees.

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::format::TransformOp;

/// The normal matrix of a placement, defined with the records it fills.
pub use crate::shared::normal_from_object;

/// The matrix of one transform step.
pub fn op_matrix(op: &TransformOp) -> DMat4 {
    match op {
        TransformOp::Translate(t) => DMat4::from_translation(DVec3::from(*t)),
        TransformOp::Scale(s) => DMat4::from_scale(DVec3::from(s.0)),
        TransformOp::RotateX(deg) => DMat4::from_rotation_x(deg.to_radians()),
        TransformOp::RotateY(deg) => DMat4::from_rotation_y(deg.to_radians()),
        TransformOp::RotateZ(deg) => DMat4::from_rotation_z(deg.to_radians()),
        TransformOp::Matrix(rows) => DMat4::from_cols_array_2d(rows).transpose(),
    }
}

/// Why a matrix cannot place an object.
#[derive(Debug, Clone, PartialEq)]
pub enum TransformProblem {
    /// An entry is NaN or infinite.
    NonFinite,
    /// The bottom row is not `[0, 0, 0, 1]`.
    NotAffine,
    /// The linear part has (numerically) zero determinant.
    Singular,
}

/// Checks that `m` is a finite, affine, invertible placement. Singular means
/// a determinant of the linear part at most 1e-8 of the cube of its largest
/// entry: the inverse, stored in f32 (8e6 is 1/eps), could not then be
/// trusted. A uniform scale of any size passes, a flattening to 1/1000 on one
/// axis passes, a zero or near-zero (1e-8) scale on one axis fails.
pub fn check_placement(m: &DMat4) -> Result<(), TransformProblem> {
    if !m.is_finite() {
        return Err(TransformProblem::NonFinite);
    }
    if m.row(3) != DVec4::new(0.0, 0.0, 0.0, 1.0) {
        return Err(TransformProblem::NotAffine);
    }
    let linear = DMat3::from_mat4(*m);
    let largest = linear.to_cols_array().iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let det = linear.determinant();
    if largest == 0.0 || det.abs() <= 1e-8 * largest.powi(3) {
        return Err(TransformProblem::Singular);
    }
    let inverse = m.inverse();
    if !inverse.is_finite() {
        return Err(TransformProblem::Singular);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::format::Triple;

    fn compose(ops: &[TransformOp]) -> DMat4 {
        ops.iter().fold(DMat4::IDENTITY, |acc, op| op_matrix(op) * acc)
    }

    #[test]
    fn steps_apply_in_the_order_written() {
        // Scale then translate: the origin lands on the translation
        let m = compose(&[TransformOp::Scale(Triple([2.0; 3])), TransformOp::Translate([1.0, 0.0, 0.0])]);
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(m.transform_point3(DVec3::X), DVec3::new(3.0, 0.0, 0.0));
        // Translate then scale: the translation is scaled too
        let m = compose(&[TransformOp::Translate([1.0, 0.0, 0.0]), TransformOp::Scale(Triple([2.0; 3]))]);
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn rotations_are_right_handed_in_degrees() {
        let m = op_matrix(&TransformOp::RotateZ(90.0));
        assert!((m.transform_vector3(DVec3::X) - DVec3::Y).length() < 1e-12);
        let m = op_matrix(&TransformOp::RotateY(90.0));
        assert!((m.transform_vector3(DVec3::Z) - DVec3::X).length() < 1e-12);
        let m = op_matrix(&TransformOp::RotateX(90.0));
        assert!((m.transform_vector3(DVec3::Y) - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn matrix_is_row_major() {
        let m = op_matrix(&TransformOp::Matrix([
            [1.0, 0.0, 0.0, 5.0],
            [0.0, 1.0, 0.0, 6.0],
            [0.0, 0.0, 1.0, 7.0],
            [0.0, 0.0, 0.0, 1.0],
        ]));
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
    }

    #[test]
    fn inverse_undoes_the_placement() {
        let m = compose(&[
            TransformOp::Scale(Triple([0.5, 2.0, 1.0])),
            TransformOp::RotateX(30.0),
            TransformOp::RotateY(-50.0),
            TransformOp::Translate([3.0, -1.0, 2.0]),
        ]);
        check_placement(&m).unwrap();
        let inv = m.inverse();
        for p in [DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), DVec3::new(-7.0, 0.5, 1e3)] {
            assert!((inv.transform_point3(m.transform_point3(p)) - p).length() < 1e-9 * (1.0 + p.length()));
        }
        assert!((m * inv - DMat4::IDENTITY).to_cols_array().iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn normals_follow_the_inverse_transpose_under_non_uniform_scale() {
        // The notes' example: scale x by 0.5 and y by 2. A surface direction
        // of the 45-degree line x = y becomes (0.5, 2); its normal (1, -1)
        // must stay perpendicular to it, which the plain matrix breaks.
        let s = op_matrix(&TransformOp::Scale(Triple([0.5, 2.0, 1.0])));
        let tangent = s.transform_vector3(DVec3::new(1.0, 1.0, 0.0));
        let n_object = DVec3::new(1.0, -1.0, 0.0);
        let n_world = normal_from_object(&s.inverse()) * n_object;
        assert!(n_world.dot(tangent).abs() < 1e-12);
        assert!((n_world.normalize() - DVec3::new(4.0, -1.0, 0.0).normalize()).length() < 1e-12);
        let wrong = s.transform_vector3(n_object);
        assert!(wrong.dot(tangent).abs() > 1.0);
    }

    #[test]
    fn degenerate_placements_are_refused() {
        assert_eq!(check_placement(&DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0))), Err(TransformProblem::Singular));
        assert_eq!(check_placement(&DMat4::from_scale(DVec3::new(1.0, 1e-9, 1.0))), Err(TransformProblem::Singular));
        assert_eq!(check_placement(&DMat4::from_scale(DVec3::splat(1e-6))), Ok(()));
        assert_eq!(check_placement(&DMat4::from_scale(DVec3::new(1.0, 1e-3, 1.0))), Ok(()));
        assert_eq!(check_placement(&DMat4::from_scale(DVec3::splat(f64::NAN))), Err(TransformProblem::NonFinite));
        let mut projective = DMat4::IDENTITY;
        projective.x_axis.w = 1.0;
        assert_eq!(check_placement(&projective), Err(TransformProblem::NotAffine));
    }
}
