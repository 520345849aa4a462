// The viewer's display pass: one full-screen triangle whose fragments read
// the accumulated sums (or the moving-camera preview) as read-only storage,
// divide by the sample count and encode sRGB. Twin of the host's division
// in gpu::renderer::render and of image::linear_to_srgb.

struct Display {
    // Size of the accumulated image, in pixels
    image_size: vec2<u32>,
    // Size of the preview image, in pixels
    preview_size: vec2<u32>,
    // Size of the surface drawn to, in pixels
    target_size: vec2<f32>,
    // Complete passes in the accumulation buffer
    count: u32,
    // Rows of the pass in progress already traced (they hold count + 1)
    rows_done: u32,
    // Non-zero: encode sRGB here (the surface format is not an sRGB one)
    encode_srgb: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> display: Display;
@group(0) @binding(1) var<storage, read> sums: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> preview: array<vec4<f32>>;

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the clip square: (-1,-1), (3,-1), (-1,3)
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

// The sRGB transfer function (IEC 61966-2-1), clamped to [0, 1]. Twin:
// image::linear_to_srgb.
fn linear_to_srgb(v: f32) -> f32 {
    let x = clamp(v, 0.0, 1.0);
    if x <= 0.0031308 {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

// The pixel of an image `size` under the fragment at `pos`, scaling the
// image to the target.
fn pixel_at(pos: vec2<f32>, size: vec2<u32>) -> vec2<u32> {
    let uv = pos / display.target_size;
    let p = vec2<u32>(max(uv * vec2<f32>(size), vec2<f32>(0.0)));
    return min(p, max(size, vec2<u32>(1u)) - vec2<u32>(1u));
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    // Pick the accumulated pixel, or the preview where no pass is complete
    let p = pixel_at(pos.xy, display.image_size);
    let count = display.count + select(0u, 1u, p.y < display.rows_done);
    var color: vec3<f32>;
    if count == 0u {
        let q = pixel_at(pos.xy, display.preview_size);
        color = preview[q.y * display.preview_size.x + q.x].xyz;
    } else {
        // Divide the sums by the count exactly as the host does
        let inv = 1.0 / f32(count);
        color = sums[p.y * display.image_size.x + p.x].xyz * inv;
    }
    if display.encode_srgb != 0u {
        color = vec3<f32>(linear_to_srgb(color.x), linear_to_srgb(color.y), linear_to_srgb(color.z));
    }
    return vec4<f32>(color, 1.0);
}
