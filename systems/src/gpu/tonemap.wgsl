// Output's tone mapping on the GPU: the frame drawn in linear HDR (`Rgba16Float`) is exposed
// and tone mapped here, pixel for pixel, into the 8-bit target (whose sRGB encode the
// hardware does on write). The same formulas as `ToneMapper::map` (engine/src/tone_mapping.rs).

struct Tone {
    params: vec4<f32>, // x: operator (0 none, 1 Reinhard, 2 ACES fit, 3 PBR Neutral), y: 2^EV
};

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> tone: Tone;

// One triangle covering the target: (-1, -1), (3, -1), (-1, 3).
@vertex
fn vs_tonemap(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

// Khronos PBR Neutral (`pbr_neutral`).
fn pbr_neutral(c_in: vec3<f32>) -> vec3<f32> {
    let f90 = 0.04;
    let start_compression = 0.8 - f90;
    let desaturation = 0.15;
    let x = min(c_in.r, min(c_in.g, c_in.b));
    var offset = f90;
    if x < 2.0 * f90 {
        offset = x - x * x / (4.0 * f90);
    }
    let c = c_in - vec3<f32>(offset);
    let peak = max(c.r, max(c.g, c.b));
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    let g = 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return c * (new_peak / peak * g) + vec3<f32>(new_peak * (1.0 - g));
}

fn tone_map(rgb: vec3<f32>) -> vec3<f32> {
    let c = max(rgb, vec3<f32>(0.0));
    let op = u32(tone.params.x);
    if op == 1u {
        return c / (vec3<f32>(1.0) + c);
    }
    if op == 2u {
        let n = c * (c * 2.51 + vec3<f32>(0.03));
        let d = c * (c * 2.43 + vec3<f32>(0.59)) + vec3<f32>(0.14);
        return clamp(n / d, vec3<f32>(0.0), vec3<f32>(1.0));
    }
    if op == 3u {
        return pbr_neutral(c);
    }
    return min(c, vec3<f32>(1.0));
}

@fragment
fn fs_tonemap(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(hdr, vec2<i32>(position.xy), 0);
    return vec4<f32>(tone_map(c.rgb * tone.params.y), clamp(c.a, 0.0, 1.0));
}
