// The GPU backend's full-screen passes that read depth, one triangle each: anti-aliasing's
// resolves, the nearest of a multisampled depth buffer's four samples (copies out of
// multisampled textures are not allowed) and supersampling's box filter (the mean of N×N
// texels in linear color, the nearest of their depths); and, for devices that cannot copy
// depth textures into buffers (OpenGL), the frame's depth as the bits of each `f32` in a
// `u32` color target, whose copy is the same bytes (`fs_depth_bits`, reading `big_depth`).
// The depth textures are bound as unfilterable float ones (WebGPU allows it; the depth in
// `.x`): naga's GLSL output has no `textureLoad` from depth textures, so the GL backend
// could not build these passes.

struct Params {
    n: u32,
}

@group(0) @binding(0) var ms_depth: texture_multisampled_2d<f32>;
@group(0) @binding(1) var big_color: texture_2d<f32>;
@group(0) @binding(2) var big_depth: texture_2d<f32>;
@group(0) @binding(3) var<uniform> params: Params;

@vertex
fn vs_full(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_depth_resolve(@builtin(position) p: vec4<f32>) -> @builtin(frag_depth) f32 {
    let c = vec2<i32>(p.xy);
    var d = textureLoad(ms_depth, c, 0).x;
    for (var s = 1; s < 4; s++) {
        d = min(d, textureLoad(ms_depth, c, s).x);
    }
    return d;
}

struct Downsampled {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_downsample(@builtin(position) p: vec4<f32>) -> Downsampled {
    let n = i32(params.n);
    let base = vec2<i32>(p.xy) * n;
    var sum = vec4<f32>(0.0);
    var d = 1.0;
    for (var y = 0; y < n; y++) {
        for (var x = 0; x < n; x++) {
            sum += textureLoad(big_color, base + vec2<i32>(x, y), 0);
            d = min(d, textureLoad(big_depth, base + vec2<i32>(x, y), 0).x);
        }
    }
    return Downsampled(sum / f32(n * n), d);
}

@fragment
fn fs_depth_bits(@builtin(position) p: vec4<f32>) -> @location(0) u32 {
    return bitcast<u32>(textureLoad(big_depth, vec2<i32>(p.xy), 0).x);
}
