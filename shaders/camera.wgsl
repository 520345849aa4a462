// Camera rays. Twin: src/cpu/camera.rs.

fn camera_ray(x: f32, y: f32) -> Ray {
    // Map the pixel position to [-1, 1] on the image plane, y up
    let ndc_x = 2.0 * x / f32(frame.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * y / f32(frame.height);
    let forward = frame.camera_forward.xyz;
    let right = frame.camera_right.xyz;
    let up = frame.camera_up.xyz;
    let direction = forward + ndc_x * right + ndc_y * up;
    return Ray(frame.camera_origin.xyz, normalize(direction));
}
