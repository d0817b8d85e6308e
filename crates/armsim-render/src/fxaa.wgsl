// Post-process edge anti-aliasing for adapters without 4x MSAA (wgpu's GL backend here), after
// the idea of FXAA: estimate the local edge direction from the luma of the four diagonal
// neighbours, blend samples taken along that direction, and fall back to the narrower blend when
// the wider one leaves the neighbourhood's luma range (it crossed another edge).

@group(0) @binding(0) var frame: texture_2d<f32>;
@group(0) @binding(1) var frame_sampler: sampler;

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    // One triangle covering the viewport.
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    var out: FullscreenOut;
    out.clip = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}

fn luma(c: vec3<f32>) -> f32 {
    // Perceptual weight on roughly gamma-encoded values.
    return sqrt(dot(c, vec3<f32>(0.299, 0.587, 0.114)));
}

fn at(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(frame, frame_sampler, uv, 0.0).rgb;
}

fn texel(p: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
    return textureLoad(frame, clamp(p, vec2<i32>(0), size - vec2<i32>(1)), 0).rgb;
}

@fragment
fn fs_fxaa(in: FullscreenOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(frame));
    let px = 1.0 / vec2<f32>(size);
    let uv = in.uv;
    // The neighbourhood by unfiltered loads (cheap on a software rasteriser); filtered samples
    // only along an edge.
    let p = vec2<i32>(in.clip.xy);
    let c = texel(p, size);
    let l_m = luma(c);
    let l_nw = luma(texel(p + vec2<i32>(-1, -1), size));
    let l_ne = luma(texel(p + vec2<i32>(1, -1), size));
    let l_sw = luma(texel(p + vec2<i32>(-1, 1), size));
    let l_se = luma(texel(p + vec2<i32>(1, 1), size));
    let l_min = min(l_m, min(min(l_nw, l_ne), min(l_sw, l_se)));
    let l_max = max(l_m, max(max(l_nw, l_ne), max(l_sw, l_se)));
    // Flat neighbourhood: nothing to smooth.
    if (l_max - l_min < max(0.0312, l_max * 0.125)) {
        return vec4<f32>(c, 1.0);
    }
    var dir = vec2<f32>(-((l_nw + l_ne) - (l_sw + l_se)), (l_nw + l_sw) - (l_ne + l_se));
    let reduce = max((l_nw + l_ne + l_sw + l_se) * 0.25 * 0.125, 1.0 / 128.0);
    let scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2<f32>(-8.0), vec2<f32>(8.0)) * px;
    let narrow = 0.5 * (at(uv + dir * (1.0 / 3.0 - 0.5)) + at(uv + dir * (2.0 / 3.0 - 0.5)));
    let wide = narrow * 0.5 + 0.25 * (at(uv - dir * 0.5) + at(uv + dir * 0.5));
    let l_wide = luma(wide);
    if (l_wide < l_min || l_wide > l_max) {
        return vec4<f32>(narrow, 1.0);
    }
    return vec4<f32>(wide, 1.0);
}
