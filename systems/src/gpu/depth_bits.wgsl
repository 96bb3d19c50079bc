// The frame's depth as the bits of each `f32` in a `u32` color target, for devices that
// cannot copy depth textures into buffers (OpenGL): the copy of this target is the same
// bytes. The depth texture is bound as an unfilterable float one (the depth in `.x`).

@group(0) @binding(0) var depth: texture_2d<f32>;

@vertex
fn vs_full(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_depth_bits(@builtin(position) p: vec4<f32>) -> @location(0) u32 {
    return bitcast<u32>(textureLoad(depth, vec2<i32>(p.xy), 0).x);
}
