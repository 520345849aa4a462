// Ray and scalar helpers. Twin: src/math.rs (same names, same operations in
// the same order; see its comments for the reasoning behind each).

struct Ray {
    origin: vec3<f32>,
    direction: vec3<f32>,
}

struct QuadraticRoots {
    found: bool,
    t0: f32,
    t1: f32,
}

struct Refraction {
    valid: bool,
    direction: vec3<f32>,
}

fn solve_quadratic(a: f32, half_b: f32, c: f32) -> QuadraticRoots {
    // Compute the discriminant of the half-b form
    let disc = half_b * half_b - a * c;
    return quadratic_roots(a, half_b, c, disc);
}

fn quadratic_roots(a: f32, half_b: f32, c: f32, disc: f32) -> QuadraticRoots {
    if disc < 0.0 || a == 0.0 {
        return QuadraticRoots(false, 0.0, 0.0);
    }
    // Take the root that adds magnitudes, then the other by Vieta
    let sign = select(-1.0, 1.0, half_b >= 0.0);
    let q = -(half_b + sign * sqrt(disc));
    if q == 0.0 {
        // half_b = 0 and disc = 0, so c = 0: a double root at the origin
        return QuadraticRoots(true, 0.0, 0.0);
    }
    let r0 = q / a;
    let r1 = c / q;
    if r0 <= r1 {
        return QuadraticRoots(true, r0, r1);
    }
    return QuadraticRoots(true, r1, r0);
}

// A matrix times a point or a direction as the sum of its columns scaled
// by the coordinates, left to right, as separate products and sums (the
// CPU's order): a driver may fuse the products of `m * v` into
// multiply-adds, which rounds differently.
fn transform_point(m: mat4x4<f32>, p: vec3<f32>) -> vec3<f32> {
    return m[0].xyz * p.x + m[1].xyz * p.y + m[2].xyz * p.z + m[3].xyz;
}

fn transform_vector(m: mat4x4<f32>, v: vec3<f32>) -> vec3<f32> {
    return m[0].xyz * v.x + m[1].xyz * v.y + m[2].xyz * v.z;
}

fn transform_normal(m: mat3x3<f32>, n: vec3<f32>) -> vec3<f32> {
    return m[0] * n.x + m[1] * n.y + m[2] * n.z;
}

fn max_component(v: vec3<f32>) -> f32 {
    return max(max(v.x, v.y), v.z);
}

fn atan_unit(a: f32) -> f32 {
    var x = a;
    var base = 0.0;
    if a > 0.41421357 {
        x = (a - 1.0) / (a + 1.0);
        base = PI / 4.0;
    }
    let z = x * x;
    let y = (((8.0537446e-2 * z - 1.3877685e-1) * z + 1.9977711e-1) * z - 3.333295e-1) * z * x + x;
    return base + y;
}

fn arctan2(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let swap = ay > ax;
    var r = atan_unit(select(ay / ax, ax / ay, swap));
    if swap {
        r = PI / 2.0 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        r = -r;
    }
    return r;
}

fn longitude(p: vec3<f32>) -> f32 {
    return 0.5 + arctan2(p.x, p.z) / (2.0 * PI);
}

fn spherical_uv(p: vec3<f32>) -> vec2<f32> {
    let v = 0.5 + arctan2(p.y, sqrt(p.x * p.x + p.z * p.z)) / PI;
    return vec2<f32>(longitude(p), v);
}

fn plane_uv(p: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(p.x, -p.z);
}

fn disk_uv(p: vec3<f32>, r: f32) -> vec2<f32> {
    return vec2<f32>(0.5 + 0.5 * p.x / r, 0.5 - 0.5 * p.z / r);
}

fn reflect_dir(d: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return d - 2.0 * dot(d, n) * n;
}

fn refract_dir(d: vec3<f32>, n: vec3<f32>, eta: f32) -> Refraction {
    let cos_i = -dot(d, n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return Refraction(false, vec3<f32>(0.0));
    }
    return Refraction(true, eta * d + (eta * cos_i - sqrt(k)) * n);
}

fn fresnel_dielectric(cos_in: f32, eta: f32) -> f32 {
    let cos_i = clamp(cos_in, 0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (r_s * r_s + r_p * r_p);
}

fn offset_ray_origin(p: vec3<f32>, p_mag: vec3<f32>, n: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    let distance = OFFSET_SCALE * max_component(p_mag);
    let offset = select(distance, -distance, dot(w, n) < 0.0);
    return p + offset * n;
}
