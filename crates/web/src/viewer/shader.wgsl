// Quarry viewer: the surface coloured by height (or by slope) with directional shading,
// the points, and a path (the leak) over everything.

struct Uniforms {
    view_proj: mat4x4<f32>,
    // xyz: eye position.
    eye: vec4<f32>,
    // xyz: unit vector towards the light.
    light: vec4<f32>,
    // x: lowest z, y: highest z, z: 1 to colour the surface by slope instead of height.
    height: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> VsOut {
    var out: VsOut;
    out.clip = u.view_proj * vec4<f32>(position, 1.0);
    out.world = position;
    return out;
}

// Height ramp, low to high: deep blue, cyan, green, sand, brown.
fn ramp(t: f32) -> vec3<f32> {
    let c0 = vec3<f32>(0.10, 0.22, 0.78);
    let c1 = vec3<f32>(0.08, 0.60, 0.82);
    let c2 = vec3<f32>(0.30, 0.72, 0.30);
    let c3 = vec3<f32>(0.92, 0.80, 0.36);
    let c4 = vec3<f32>(0.66, 0.40, 0.26);
    let s = clamp(t, 0.0, 1.0) * 4.0;
    if (s < 1.0) {
        return mix(c0, c1, s);
    } else if (s < 2.0) {
        return mix(c1, c2, s - 1.0);
    } else if (s < 3.0) {
        return mix(c2, c3, s - 2.0);
    }
    return mix(c3, c4, s - 3.0);
}

fn height_t(z: f32) -> f32 {
    return (z - u.height.x) / max(u.height.y - u.height.x, 1e-6);
}

@fragment
fn fs_surface(in: VsOut) -> @location(0) vec4<f32> {
    // Face normal from screen-space derivatives: flat shading, crisp bench faces.
    let n0 = normalize(cross(dpdx(in.world), dpdy(in.world)));
    let to_eye = normalize(u.eye.xyz - in.world);
    // Two-sided: turn the normal towards the viewer.
    let n = select(-n0, n0, dot(n0, to_eye) >= 0.0);
    let diffuse = max(dot(n, u.light.xyz), 0.0);
    // Slope: the angle from the horizontal, 0 (flat) to 90 degrees (a wall).
    let slope = acos(clamp(abs(n0.z), 0.0, 1.0)) / 1.5707964;
    let t = select(height_t(in.world.z), slope, u.height.z > 0.5);
    let c = ramp(t) * (0.30 + 0.70 * diffuse);
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_points(in: VsOut) -> @location(0) vec4<f32> {
    let c = ramp(height_t(in.world.z));
    return vec4<f32>(mix(c, vec3<f32>(1.0, 1.0, 1.0), 0.35), 1.0);
}

// The leak's path: pure red, drawn over everything.
@fragment
fn fs_path(in: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 1.0);
}

// A surface or lines with their own colours (regions, overlap faces; the skeleton and
// portal outlines).
struct ColoredOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_colored(@location(0) position: vec3<f32>, @location(1) color: vec4<f32>) -> ColoredOut {
    var out: ColoredOut;
    out.clip = u.view_proj * vec4<f32>(position, 1.0);
    out.world = position;
    out.color = color;
    return out;
}

@fragment
fn fs_colored(in: ColoredOut) -> @location(0) vec4<f32> {
    let n0 = normalize(cross(dpdx(in.world), dpdy(in.world)));
    let to_eye = normalize(u.eye.xyz - in.world);
    let n = select(-n0, n0, dot(n0, to_eye) >= 0.0);
    let diffuse = max(dot(n, u.light.xyz), 0.0);
    return vec4<f32>(in.color.rgb * (0.35 + 0.65 * diffuse), 1.0);
}

// Lines in their own colour, unshaded, over everything.
@fragment
fn fs_line(in: ColoredOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color.rgb, 1.0);
}
