// Camera rays. Twin: src/cpu/camera.rs.

fn camera_sample_ray(x: f32, y: f32, lens: vec2<f32>) -> Ray {
    // Map the pixel position to [-1, 1] on the image plane, y up
    let ndc_x = 2.0 * x / f32(frame.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * y / f32(frame.height);
    let origin = frame.camera_origin.xyz;
    let forward = frame.camera_forward.xyz;
    let right = frame.camera_right.xyz;
    let up = frame.camera_up.xyz;
    if frame.projection == PROJECTION_ORTHOGRAPHIC {
        return Ray(origin + ndc_x * right + ndc_y * up, forward);
    }
    if frame.projection == PROJECTION_EQUIRECTANGULAR {
        let longitude = ndc_x * PI;
        let latitude = ndc_y * (PI / 2.0);
        let across = sin(longitude) * normalize(right) + cos(longitude) * forward;
        return Ray(origin, normalize(cos(latitude) * across + sin(latitude) * normalize(up)));
    }
    if frame.projection == PROJECTION_FISHEYE {
        // The circle inscribed in the image: the shorter side spans [-1, 1]
        let side = f32(min(frame.width, frame.height));
        let a = ndc_x * f32(frame.width) / side;
        let b = ndc_y * f32(frame.height) / side;
        let r = sqrt(a * a + b * b);
        if r > 1.0 {
            return Ray(origin, vec3<f32>(0.0));
        }
        let angle = r * frame.lens.z;
        var off = vec3<f32>(0.0);
        if r > 0.0 {
            off = (a / r) * normalize(right) + (b / r) * normalize(up);
        }
        return Ray(origin, normalize(cos(angle) * forward + sin(angle) * off));
    }
    let direction = forward + ndc_x * right + ndc_y * up;
    if frame.lens.x > 0.0 {
        // The pinhole ray meets the plane in focus at distance lens.y along forward
        let focus = origin + frame.lens.y * direction;
        let start = origin + frame.lens.x * (lens.x * normalize(right) + lens.y * normalize(up));
        return Ray(start, normalize(focus - start));
    }
    return Ray(origin, normalize(direction));
}
