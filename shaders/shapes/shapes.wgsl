// Dispatch on the shape kind tag. Twin: src/shapes/mod.rs.

fn intersect_shape(kind: u32, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    switch kind {
        case SHAPE_SPHERE: {
            return intersect_sphere(o, d, t_max);
        }
        case SHAPE_PLANE: {
            return intersect_plane(o, d, t_max);
        }
        default: {
            return NO_HIT;
        }
    }
}

fn shape_surface(kind: u32, p: vec3<f32>) -> ShapeSurface {
    switch kind {
        case SHAPE_SPHERE: {
            return sphere_surface(p);
        }
        default: {
            return plane_surface(p);
        }
    }
}
