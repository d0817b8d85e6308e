// armsim-render: one scene shader module. Three pipelines use it: the shadow pass (vs_shadow),
// the lit robot (vs_main/fs_main) and the ground grid (vs_grid/fs_grid). World frame: URDF's, z up.
// Colours are linear; the target is sRGB, so the hardware encodes on store.

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    // Unit vector from the scene towards the light (xyz), w unused.
    light_dir: vec4<f32>,
    // Camera position (xyz), w unused.
    camera_pos: vec4<f32>,
    // Background colour (rgb); w: the alpha of the ground and the background, 0 where the CPU
    // smoothing pass runs (alpha marks the pixels that geometry covers, crate::smoothing), else 1.
    background: vec4<f32>,
    // x: ambient fraction, y: shadows on (1) or off (0), z: grid half extent [m],
    // w: shadow-map texel size in NDC units (PCF offsets).
    params: vec4<f32>,
    // Grid centre (xy) [m]; z: ground height [m]; w unused.
    grid: vec4<f32>,
};

struct Draw {
    model: mat4x4<f32>,
    // Inverse transpose of the model's 3x3 (columns in xyz), for normals under scaling.
    normal_matrix: mat4x4<f32>,
    color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var<uniform> draw: Draw;
@group(2) @binding(0) var shadow_map: texture_depth_2d;
@group(2) @binding(1) var shadow_sampler: sampler_comparison;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    return globals.light_view_proj * draw.model * vec4<f32>(v.position, 1.0);
}

// A triangle over the whole target at the far plane. Drawn with the depth test `always` under a
// scissor, it resets that region of a depth target to 1, as a clear would (a partial shadow map).
@vertex
fn vs_depth_far(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 1.0, 1.0);
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // The point in the light's clip space (orthographic: affine in the world, so interpolating it
    // is exact), pushed along the normal against shadow acne.
    @location(2) light: vec3<f32>,
};

// `world` offset along the unit `normal` (more at grazing light), in the light's clip space.
fn light_space(world: vec3<f32>, normal: vec3<f32>) -> vec3<f32> {
    let cos_l = clamp(dot(normal, globals.light_dir.xyz), 0.0, 1.0);
    let offset_world = world + normal * (0.004 * (1.0 - cos_l) + 0.001);
    return (globals.light_view_proj * vec4<f32>(offset_world, 1.0)).xyz;
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let world = draw.model * vec4<f32>(v.position, 1.0);
    out.world = world.xyz;
    out.clip = globals.view_proj * world;
    out.normal = (draw.normal_matrix * vec4<f32>(v.normal, 0.0)).xyz;
    out.light = light_space(world.xyz, normalize(out.normal));
    return out;
}

// Fraction of light reaching a point at `light` (its light clip-space position; 1 lit, 0
// shadowed): one lookup of the comparison sampler, whose linear filter blends the four nearest
// depth tests (2x2 PCF).
fn light_visibility(light: vec3<f32>) -> f32 {
    if (globals.params.y < 0.5) {
        return 1.0;
    }
    let uv = vec2<f32>(light.x * 0.5 + 0.5, 0.5 - light.y * 0.5);
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 || light.z > 1.0) {
        return 1.0;
    }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, light.z - 0.0015);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in), 1.0);
}

// The reference ("ghost") arm: lit the same way, unshadowed, its colour's alpha blended over the
// scene.
@fragment
fn fs_ghost(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade_lit(in, 1.0), draw.color.a);
}

fn shade(in: VertexOut) -> vec3<f32> {
    return shade_lit(in, light_visibility(in.light));
}

fn shade_lit(in: VertexOut, vis: f32) -> vec3<f32> {
    var n = normalize(in.normal);
    let view = normalize(globals.camera_pos.xyz - in.world);
    // Two-sided: meshes with inward or inconsistent winding still shade.
    if (dot(n, view) < 0.0) {
        n = -n;
    }
    let l = globals.light_dir.xyz;
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + view);
    let specular = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
    let ambient = globals.params.x;
    // A soft fill from the camera side so faces turned from the light keep their shape.
    let fill = 0.15 * max(dot(n, view), 0.0);
    let base = draw.color.rgb;
    return base * (ambient + fill + (1.0 - ambient) * diffuse * vis) + vec3<f32>(specular * vis);
}

struct GridOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) light: vec3<f32>,
};

@vertex
fn vs_grid(@builtin(vertex_index) i: u32) -> GridOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let c = corners[i];
    let world = vec3<f32>(globals.grid.xy + c * globals.params.z, globals.grid.z);
    var out: GridOut;
    out.world = world;
    out.clip = globals.view_proj * vec4<f32>(world, 1.0);
    out.light = light_space(world, vec3<f32>(0.0, 0.0, 1.0));
    return out;
}

// Anti-aliased grid lines: minor every 0.1 m, major every 1 m, about one pixel wide.
@fragment
fn fs_grid(in: GridOut) -> @location(0) vec4<f32> {
    let p = in.world.xy;
    let r = length(p - globals.grid.xy) / globals.params.z;
    let fade = clamp((r - 0.6) / 0.4, 0.0, 1.0);
    let minor_c = p * 10.0;
    let d = max(fwidth(minor_c), vec2<f32>(1e-6));
    let gm = abs(fract(minor_c - 0.5) - 0.5) / d;
    let minor = 1.0 - clamp(min(gm.x, gm.y), 0.0, 1.0);
    let major_c = p;
    let gM = abs(fract(major_c - 0.5) - 0.5) / (d * 0.1);
    let major = 1.0 - clamp(min(gM.x, gM.y) / 1.5, 0.0, 1.0);
    var rgb = mix(vec3<f32>(0.62, 0.64, 0.67), vec3<f32>(0.45, 0.47, 0.50), minor * 0.6);
    rgb = mix(rgb, vec3<f32>(0.30, 0.32, 0.35), major);
    let vis = light_visibility(in.light);
    let ambient = globals.params.x;
    let diffuse = max(globals.light_dir.z, 0.0);
    rgb = rgb * (ambient + (1.0 - ambient) * diffuse * (0.35 + 0.65 * vis));
    // Fade into the background towards the edge of the grid.
    return vec4<f32>(mix(rgb, globals.background.rgb, fade), globals.background.w);
}
