// limner's GPU shading: the same lighting equation, shading models, metallic-roughness BRDF,
// alpha modes and samplers as the CPU pipeline (systems/src/shading/, surface.rs,
// sampling.rs, texturing.rs), for cross-checking and for speed.

struct FrameUniform {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,      // xyz: camera position; w: 1 for orthographic
    forward: vec4<f32>,  // xyz: camera forward (unit)
    ambient: vec4<f32>,  // rgb: ambient color × intensity; w: light count
    viewport: vec4<f32>, // xy: viewport size in pixels
    fog: vec4<f32>,       // x: falloff (0 none, 1 linear, 2 exponential, 3 exp²), y: start or density, z: end
    fog_color: vec4<f32>, // rgb: the fog color
};

struct Light {
    position: vec4<f32>,  // xyz; w: kind (0 directional, 1 point, 2 spot)
    direction: vec4<f32>, // xyz: directional → towards the light, spot → spot direction; w: range
    radiance: vec4<f32>,  // rgb: color × intensity; w: cos inner
    cone: vec4<f32>,      // x: cos outer
    shadow: vec4<f32>,        // x: first shadow view (-1: none), y: kind (0 cascades, 1 spot, 2 cube), z: depth bias, w: normal bias
    shadow_params: vec4<f32>, // x: PCF radius, y: view count
    splits: vec4<f32>,        // cascade split depths
};

// One shadow view (`ShadowView`).
struct ShadowView {
    view_proj: mat4x4<f32>,
    params: vec4<f32>,  // x: map size, y: texel size, z: 1 for orthographic
    forward: vec4<f32>,
    origin: vec4<f32>,
};

struct Instance {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    material: vec4<u32>, // x: material index, y: 1 when the mesh has tangents
};

// A texture slot's coordinate mapping: uv' = R(rotation) · (scale ∘ uv) + offset
// (`UvTransform::apply`).
struct TextureSlot {
    scale_offset: vec4<f32>, // scale x, y, offset x, y
    rotation: vec4<f32>,     // cos, sin, uv set (0 or 1), unused
};

struct Material {
    base_color: vec4<f32>,
    coeffs: vec4<f32>,   // ambient, diffuse, specular, shininess
    pbr: vec4<f32>,      // metallic, roughness, normal scale, occlusion strength
    emissive: vec4<f32>, // rgb: emissive; w: alpha cutoff
    flags: vec4<u32>,    // x: shading, y: specular, z: texture bits, w: alpha mode
    slots: array<TextureSlot, 5>, // base color, metallic-roughness, normal, occlusion, emissive
};

// Bits of Material.flags.z: which slots have a texture bound.
const HAS_BASE: u32 = 1u;
const HAS_MR: u32 = 2u;
const HAS_NORMAL: u32 = 4u;
const HAS_OCCLUSION: u32 = 8u;
const HAS_EMISSIVE: u32 = 16u;

const PI: f32 = 3.14159265358979323846;

// Image-based lighting (systems/src/lighting/ibl.rs, gpu/environment.rs).
struct EnvironmentUniform {
    levels: array<vec4<u32>, 5>, // per specular level: width, height, first texel
    lut: vec4<u32>,              // x: the BRDF table's first texel, y: its side
    sh: array<vec4<f32>, 9>,     // diffuse harmonics (irradiance / π)
    params: vec4<f32>,           // x: intensity, y: 1 when lit, z: 1 when the background
    pbr_ambient: vec4<f32>,      // the metallic-roughness model's ambient light
    viewport: vec4<f32>,         // x, y, width, height
    inverse_view_proj: mat4x4<f32>,
};

// Each pipeline is specialized for one material kind, so the shading branches fold away.
override SHADING: u32 = 2u;    // 0 flat, 1 gouraud, 2 phong, 3 unlit, 4 metallic-roughness
override SPECULAR: u32 = 1u;   // 0 phong, 1 blinn-phong
override TEXTURED: bool = false; // a base color texture is bound
override ALPHA_MODE: u32 = 0u; // 0 opaque, 1 mask, 2 blend
override WIDE_LINES: bool = false; // lines wider than a pixel, as screen-space quads

@group(0) @binding(0) var<uniform> frame: FrameUniform;
@group(0) @binding(1) var<uniform> lights: array<Light, 64>;
@group(0) @binding(2) var<storage, read> instances: array<Instance>;
@group(0) @binding(3) var<storage, read> materials: array<Material>;
@group(0) @binding(4) var<uniform> shadow_views: array<ShadowView, 64>;
@group(0) @binding(5) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(6) var shadow_sampler: sampler_comparison;
@group(0) @binding(7) var<storage, read> env_texels: array<vec4<f32>>;
@group(0) @binding(8) var<uniform> environment: EnvironmentUniform;
@group(1) @binding(0) var base_texture: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
@group(1) @binding(2) var mr_texture: texture_2d<f32>;
@group(1) @binding(3) var mr_sampler: sampler;
@group(1) @binding(4) var normal_texture: texture_2d<f32>;
@group(1) @binding(5) var normal_sampler: sampler;
@group(1) @binding(6) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(7) var occlusion_sampler: sampler;
@group(1) @binding(8) var emissive_texture: texture_2d<f32>;
@group(1) @binding(9) var emissive_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) uv1: vec2<f32>,
    @location(4) color: vec4<f32>,
    @location(5) tangent: vec4<f32>,
    @location(6) centroid: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uvs: vec4<f32>, // xy: set 0, zw: set 1
    @location(3) color: vec4<f32>,
    @location(4) gouraud_diffuse: vec3<f32>,
    @location(5) gouraud_specular: vec3<f32>,
    @location(6) @interpolate(flat) flat_centroid: vec3<f32>,
    @location(7) @interpolate(flat) flat_normal: vec3<f32>,
    // The material, read once per vertex rather than per fragment.
    @location(8) @interpolate(flat) base_color: vec4<f32>,
    @location(9) @interpolate(flat) coeffs: vec4<f32>,
    // World-space tangent (the model matrix applied, as on the CPU) and handedness.
    @location(10) tangent: vec4<f32>,
    // x: material index, y: 1 when the mesh has tangents.
    @location(11) @interpolate(flat) ids: vec2<u32>,
    // The base color slot's mapping (read per vertex, as the material above); `.w` of the
    // rotation carries the alpha cutoff.
    @location(12) @interpolate(flat) base_scale_offset: vec4<f32>,
    @location(13) @interpolate(flat) base_rotation: vec4<f32>,
};

fn distance_attenuation(d: f32, range: f32) -> f32 {
    let r = d / range;
    let window = clamp(1.0 - r * r * r * r, 0.0, 1.0);
    return window * window / max(d * d, 1e-8);
}

fn spot_attenuation(cos_angle: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let t = clamp((cos_angle - cos_outer) / max(cos_inner - cos_outer, 1e-6), 0.0, 1.0);
    return t * t;
}

fn view_vector(p: vec3<f32>) -> vec3<f32> {
    if frame.eye.w > 0.5 {
        return -frame.forward.xyz;
    }
    let d = frame.eye.xyz - p;
    if dot(d, d) > 0.0 {
        return normalize(d);
    }
    return -frame.forward.xyz;
}

// The unit direction towards light `i` and the radiance arriving at `p`
// (`LightSample::incidence`); `valid` is false when `p` sits on a point or spot light.
struct Incidence {
    l: vec3<f32>,
    radiance: vec3<f32>,
    valid: bool,
};

fn incidence(i: u32, p: vec3<f32>) -> Incidence {
    let light = lights[i];
    let kind = u32(light.position.w);
    var out: Incidence;
    out.radiance = light.radiance.rgb;
    out.valid = true;
    if kind == 0u {
        out.l = light.direction.xyz;
        return out;
    }
    let d = light.position.xyz - p;
    let dist = length(d);
    if dist <= 0.0 {
        out.valid = false;
        return out;
    }
    out.l = d / dist;
    out.radiance = out.radiance * distance_attenuation(dist, light.direction.w);
    if kind == 2u {
        out.radiance = out.radiance * spot_attenuation(dot(-out.l, light.cone.yzw), light.radiance.w, light.cone.x);
    }
    return out;
}

// The cube face of direction `d` (`lighting::shadows::cube_face`).
fn cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(0u, 1u, d.x < 0.0);
    }
    if a.y >= a.z {
        return select(2u, 3u, d.y < 0.0);
    }
    return select(4u, 5u, d.z < 0.0);
}

// The fraction of light `i` reaching `p` (normal `n`, unit direction to the light `l`):
// `ShadowLookup::visibility`, the same view choice, biases and PCF taps.
fn shadow_visibility(i: u32, p: vec3<f32>, n: vec3<f32>, l: vec3<f32>) -> f32 {
    let light = lights[i];
    if light.shadow.x < 0.0 {
        return 1.0;
    }
    let kind = u32(light.shadow.y);
    var index = 0u;
    if kind == 0u {
        let depth = dot(p - frame.eye.xyz, frame.forward.xyz);
        let count = u32(light.shadow_params.y);
        index = count;
        for (var k = 0u; k < count; k = k + 1u) {
            if depth <= light.splits[k] {
                index = k;
                break;
            }
        }
        if index == count {
            return 1.0;
        }
    } else if kind == 2u {
        index = cube_face(p - light.position.xyz);
    }
    let layer = u32(light.shadow.x) + index;
    let view = shadow_views[layer];
    var texel = view.params.y;
    if view.params.z < 0.5 {
        texel = texel * max(dot(p - view.origin.xyz, view.forward.xyz), 0.0);
    }
    let q = p + n * (light.shadow.w * texel) + l * light.shadow.z;
    let clip = view.view_proj * vec4<f32>(q, 1.0);
    if !(clip.w > 0.0) {
        return 1.0;
    }
    let ndc = clip.xyz / clip.w;
    if !(ndc.z <= 1.0) {
        return 1.0;
    }
    let size = view.params.x;
    let tx = i32(floor((ndc.x + 1.0) * 0.5 * size));
    let ty = i32(floor((1.0 - ndc.y) * 0.5 * size));
    let r = i32(light.shadow_params.x);
    let side = i32(size);
    let array_size = vec2<f32>(textureDimensions(shadow_maps));
    var lit = 0.0;
    for (var y = ty - r; y <= ty + r; y = y + 1) {
        for (var x = tx - r; x <= tx + r; x = x + 1) {
            if x < 0 || y < 0 || x >= side || y >= side {
                lit = lit + 1.0;
            } else {
                let uv = (vec2<f32>(f32(x), f32(y)) + vec2<f32>(0.5)) / array_size;
                lit = lit + textureSampleCompareLevel(shadow_maps, shadow_sampler, uv, layer, ndc.z);
            }
        }
    }
    let taps = f32((2 * r + 1) * (2 * r + 1));
    return lit / taps;
}

struct Lighting {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
};

fn light_point(coeffs: vec4<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> Lighting {
    var out: Lighting;
    out.diffuse = frame.ambient.rgb * coeffs.x;
    out.specular = vec3<f32>(0.0);
    let count = u32(frame.ambient.w);
    for (var i = 0u; i < count; i = i + 1u) {
        let inc = incidence(i, p);
        if !inc.valid {
            continue;
        }
        let l = inc.l;
        let n_dot_l = dot(n, l);
        if !(n_dot_l > 0.0) {
            continue;
        }
        let radiance = inc.radiance * shadow_visibility(i, p, n, l);
        out.diffuse = out.diffuse + radiance * (coeffs.y * n_dot_l);
        if coeffs.z > 0.0 {
            var term = 0.0;
            if SPECULAR == 0u {
                let r = 2.0 * n_dot_l * n - l;
                term = max(dot(r, v), 0.0);
            } else {
                let hv = l + v;
                if dot(hv, hv) > 0.0 {
                    term = max(dot(n, normalize(hv)), 0.0);
                }
            }
            if term > 0.0 {
                out.specular = out.specular + radiance * (coeffs.z * pow(term, coeffs.w));
            }
        }
    }
    return out;
}

// glTF metallic-roughness (systems/src/lighting/pbr.rs `shade`).
struct PbrInputs {
    base_color: vec3<f32>,
    metallic: f32,
    roughness: f32,
    occlusion: f32,
    emissive: vec3<f32>,
};

fn distribution_ggx(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

fn visibility_smith_ggx(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let sum = gv + gl;
    if sum > 0.0 {
        return 0.5 / sum;
    }
    return 0.0;
}

fn fresnel_schlick(f0: vec3<f32>, v_dot_h: f32) -> vec3<f32> {
    let k = clamp(1.0 - v_dot_h, 0.0, 1.0);
    let k2 = k * k;
    return f0 + (vec3<f32>(1.0) - f0) * (k2 * k2 * k);
}

// glam's lerp, `a + (b − a)·t` (WGSL's mix rounds differently).
fn lerp3(a: vec3<f32>, b: vec3<f32>, t: f32) -> vec3<f32> {
    return a + (b - a) * t;
}

fn env_texel(offset: u32, w: i32, x: i32, y: i32) -> vec3<f32> {
    return env_texels[offset + u32(y * w + x)].rgb;
}

// `PrefilteredEnvironment::sample`: level `k` at unit direction `d`, bilinear, wrapping in u.
fn env_sample(k: u32, d: vec3<f32>) -> vec3<f32> {
    let level = environment.levels[k];
    let u = 0.5 + atan2(d.x, -d.z) / (2.0 * PI);
    let v = acos(clamp(d.y, -1.0, 1.0)) / PI;
    let w = i32(level.x);
    let h = i32(level.y);
    let x = u * f32(level.x) - 0.5;
    let y = v * f32(level.y) - 0.5;
    let xf = floor(x);
    let yf = floor(y);
    let fx = x - xf;
    let fy = y - yf;
    var x0 = i32(xf) % w;
    if x0 < 0 {
        x0 = x0 + w;
    }
    let x1 = (x0 + 1) % w;
    let y0 = clamp(i32(yf), 0, h - 1);
    let y1 = clamp(i32(yf) + 1, 0, h - 1);
    let top = lerp3(env_texel(level.z, w, x0, y0), env_texel(level.z, w, x1, y0), fx);
    let bottom = lerp3(env_texel(level.z, w, x0, y1), env_texel(level.z, w, x1, y1), fx);
    return lerp3(top, bottom, fy);
}

// `PrefilteredEnvironment::specular`.
fn env_specular(r: vec3<f32>, roughness: f32) -> vec3<f32> {
    let at = clamp(roughness, 0.0, 1.0) * 4.0;
    let k = min(u32(at), 3u);
    let t = at - f32(k);
    let low = env_sample(k, r);
    if t > 0.0 {
        return lerp3(low, env_sample(k + 1u, r), t);
    }
    return low;
}

// `PrefilteredEnvironment::diffuse`.
fn env_diffuse(n: vec3<f32>) -> vec3<f32> {
    let c = environment.sh;
    let e = c[0].rgb + c[1].rgb * n.y + c[2].rgb * n.z + c[3].rgb * n.x
        + c[4].rgb * (n.x * n.y) + c[5].rgb * (n.y * n.z) + c[6].rgb * (3.0 * n.z * n.z - 1.0)
        + c[7].rgb * (n.x * n.z) + c[8].rgb * (n.x * n.x - n.y * n.y);
    return max(e, vec3<f32>(0.0));
}

// `ibl::brdf`: the split-sum table, bilinear.
fn env_brdf(n_dot_v: f32, roughness: f32) -> vec2<f32> {
    let side = environment.lut.y;
    let last = f32(side - 1u);
    let x = clamp(n_dot_v, 0.0, 1.0) * last;
    let y = clamp(roughness, 0.0, 1.0) * last;
    let x0 = min(u32(x), side - 2u);
    let y0 = min(u32(y), side - 2u);
    let fx = x - f32(x0);
    let fy = y - f32(y0);
    let base = environment.lut.x;
    let a = env_texels[base + y0 * side + x0].xy;
    let b = env_texels[base + y0 * side + x0 + 1u].xy;
    let c = env_texels[base + (y0 + 1u) * side + x0].xy;
    let d = env_texels[base + (y0 + 1u) * side + x0 + 1u].xy;
    let top = a + (b - a) * fx;
    let bottom = c + (d - c) * fx;
    return top + (bottom - top) * fy;
}

// `EnvironmentLighting::reflect`: Fdez-Agüera's split sum.
fn env_reflect(n: vec3<f32>, v: vec3<f32>, n_dot_v: f32, roughness: f32, c_diff: vec3<f32>, f0: vec3<f32>) -> vec3<f32> {
    let ab = env_brdf(n_dot_v, roughness);
    let fr = max(vec3<f32>(1.0 - roughness), f0) - f0;
    let k = 1.0 - n_dot_v;
    let k_s = f0 + fr * (k * k * k * k * k);
    let fss_ess = k_s * ab.x + vec3<f32>(ab.y);
    let ems = 1.0 - (ab.x + ab.y);
    let f_avg = f0 + (vec3<f32>(1.0) - f0) / 21.0;
    let fms_ems = fss_ess * f_avg * ems / (vec3<f32>(1.0) - f_avg * ems);
    let k_d = c_diff * (vec3<f32>(1.0) - fss_ess - fms_ems);
    let r = 2.0 * dot(n, v) * n - v;
    let specular = env_specular(r, roughness);
    let diffuse = env_diffuse(n);
    return (fss_ess * specular + (fms_ems + k_d) * diffuse) * environment.params.x;
}

// The environment as the background: a full-screen triangle, each pixel's ray unprojected
// from its center (`Background::at` in systems/src/shading/mod.rs).
@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 1.0, 1.0);
}

@fragment
fn fs_background(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let vp = environment.viewport;
    let ndc_x = (pos.x - vp.x) / vp.z * 2.0 - 1.0;
    let ndc_y = 1.0 - (pos.y - vp.y) / vp.w * 2.0;
    let near = environment.inverse_view_proj * vec4<f32>(ndc_x, ndc_y, 0.0, 1.0);
    let mid = environment.inverse_view_proj * vec4<f32>(ndc_x, ndc_y, 0.5, 1.0);
    var d = mid.xyz / mid.w - near.xyz / near.w;
    if dot(d, d) > 0.0 {
        d = normalize(d);
    } else {
        d = vec3<f32>(0.0, 0.0, -1.0);
    }
    return vec4<f32>(env_sample(0u, d) * environment.params.x, 1.0);
}

fn shade_pbr(inputs: PbrInputs, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let metallic = clamp(inputs.metallic, 0.0, 1.0);
    let r = clamp(inputs.roughness, 0.0, 1.0);
    let alpha = max(r * r, 1e-3);
    let c_diff = inputs.base_color * (1.0 - metallic);
    // glam's lerp: a + (b − a)·t.
    let f0 = vec3<f32>(0.04) + (inputs.base_color - vec3<f32>(0.04)) * metallic;
    let n_dot_v = max(abs(dot(n, v)), 1e-4);
    var color = frame.ambient.rgb * inputs.base_color * inputs.occlusion + inputs.emissive;
    if environment.params.y > 0.5 {
        // The classic models' ambient includes the environment's mean; this one's does not.
        color = environment.pbr_ambient.rgb * inputs.base_color * inputs.occlusion + inputs.emissive;
        color = color + env_reflect(n, v, n_dot_v, r, c_diff, f0) * inputs.occlusion;
    }
    let count = u32(frame.ambient.w);
    for (var i = 0u; i < count; i = i + 1u) {
        let inc = incidence(i, p);
        if !inc.valid {
            continue;
        }
        let l = inc.l;
        let n_dot_l = dot(n, l);
        if !(n_dot_l > 0.0) {
            continue;
        }
        let radiance = inc.radiance * shadow_visibility(i, p, n, l);
        var h = n;
        let hv = l + v;
        if dot(hv, hv) > 0.0 {
            h = normalize(hv);
        }
        let fresnel = fresnel_schlick(f0, max(dot(v, h), 0.0));
        let d = distribution_ggx(max(dot(n, h), 0.0), alpha);
        let vis = visibility_smith_ggx(n_dot_l, n_dot_v, alpha);
        let diffuse = (vec3<f32>(1.0) - fresnel) * c_diff / PI;
        let specular = fresnel * (d * vis);
        color = color + (diffuse + specular) * radiance * n_dot_l;
    }
    return color;
}

// The coordinates a slot samples at: its uv set, then its transform.
fn mapped_uv(scale_offset: vec4<f32>, rotation: vec4<f32>, uvs: vec4<f32>) -> vec2<f32> {
    let uv = select(uvs.xy, uvs.zw, rotation.z > 0.5);
    let x = uv.x * scale_offset.x;
    let y = uv.y * scale_offset.y;
    let c = rotation.x;
    let s = rotation.y;
    return vec2<f32>(c * x + s * y, -s * x + c * y) + scale_offset.zw;
}

// The coordinates slot `k` of material `m` samples at.
fn slot_uv(m: u32, k: u32, uvs: vec4<f32>) -> vec2<f32> {
    let slot = materials[m].slots[k];
    return mapped_uv(slot.scale_offset, slot.rotation, uvs);
}

// How both uv sets change per pixel step in x and y (the level of detail's footprint),
// taken where control flow is uniform so the samples below may sit in branches.
struct Footprint {
    dx: vec4<f32>,
    dy: vec4<f32>,
}

// A uv change through a slot's transform (its linear part: no offset).
fn mapped_duv(scale_offset: vec4<f32>, rotation: vec4<f32>, duvs: vec4<f32>) -> vec2<f32> {
    return mapped_uv(vec4<f32>(scale_offset.xy, 0.0, 0.0), rotation, duvs);
}

// Samples slot `k` of material `m` with the footprint's level of detail.
fn sample_slot(t: texture_2d<f32>, s: sampler, m: u32, k: u32, uvs: vec4<f32>, fp: Footprint) -> vec4<f32> {
    let slot = materials[m].slots[k];
    let uv = mapped_uv(slot.scale_offset, slot.rotation, uvs);
    let dx = mapped_duv(slot.scale_offset, slot.rotation, fp.dx);
    let dy = mapped_duv(slot.scale_offset, slot.rotation, fp.dy);
    return textureSampleGrad(t, s, uv, dx, dy);
}

fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    if dot(v, v) > 0.0 {
        return normalize(v);
    }
    return vec3<f32>(0.0);
}

@vertex
fn vs_main(v: VertexIn, @builtin(instance_index) instance_index: u32) -> VertexOut {
    let inst = instances[instance_index];
    let m = materials[inst.material.x];
    let world = (inst.model * vec4<f32>(v.position, 1.0)).xyz;
    let n3 = mat3x3<f32>(inst.normal[0].xyz, inst.normal[1].xyz, inst.normal[2].xyz);
    let normal = normalize_or_zero(n3 * v.normal);
    var out: VertexOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    if WIDE_LINES {
        // Push this endpoint half the width to its side of the segment, in pixels (y down,
        // as `projection/lines.rs` does on the CPU).
        let other = frame.view_proj * (inst.model * vec4<f32>(v.tangent.xyz, 1.0));
        let size = frame.viewport.xy;
        let here_px = vec2<f32>(out.clip.x / out.clip.w + 1.0, 1.0 - out.clip.y / out.clip.w) * 0.5 * size;
        let there_px = vec2<f32>(other.x / other.w + 1.0, 1.0 - other.y / other.w) * 0.5 * size;
        var d = there_px - here_px;
        if dot(d, d) > 0.0 {
            d = normalize(d);
        }
        let n_px = vec2<f32>(-d.y, d.x) * v.tangent.w;
        out.clip = vec4<f32>(
            out.clip.x + n_px.x * 2.0 / size.x * out.clip.w,
            out.clip.y - n_px.y * 2.0 / size.y * out.clip.w,
            out.clip.z,
            out.clip.w,
        );
    }
    out.world = world;
    out.normal = normal;
    out.uvs = vec4<f32>(v.uv, v.uv1);
    out.color = v.color;
    out.base_color = m.base_color;
    out.coeffs = m.coeffs;
    out.flat_centroid = (inst.model * vec4<f32>(v.centroid, 1.0)).xyz;
    out.flat_normal = normal;
    out.tangent = vec4<f32>((inst.model * vec4<f32>(v.tangent.xyz, 0.0)).xyz, v.tangent.w);
    out.ids = inst.material.xy;
    out.base_scale_offset = m.slots[0].scale_offset;
    out.base_rotation = vec4<f32>(m.slots[0].rotation.xyz, m.emissive.w);
    out.gouraud_diffuse = vec3<f32>(0.0);
    out.gouraud_specular = vec3<f32>(0.0);
    if SHADING == 1u {
        let lit = light_point(m.coeffs, world, normal, view_vector(world));
        out.gouraud_diffuse = lit.diffuse;
        out.gouraud_specular = lit.specular;
    }
    return out;
}

// The depth-only shadow passes: the caster's instance carries its shadow view in
// `material.z`.
@vertex
fn vs_shadow(v: VertexIn, @builtin(instance_index) instance_index: u32) -> @builtin(position) vec4<f32> {
    let inst = instances[instance_index];
    let world = inst.model * vec4<f32>(v.position, 1.0);
    return shadow_views[inst.material.z].view_proj * world;
}

// Metallic-roughness: the material textures sampled, the normal mapped, the BRDF evaluated
// (`ShadeContext::shade_metallic_roughness`). `base` has the base texture applied already.
fn metallic_roughness(in: VertexOut, base: vec3<f32>, facing: f32, fp: Footprint) -> vec3<f32> {
    let m = in.ids.x;
    let bits = materials[m].flags.z;
    let factors = materials[m].pbr;
    var inputs: PbrInputs;
    inputs.base_color = base;
    inputs.metallic = factors.x;
    inputs.roughness = factors.y;
    if (bits & HAS_MR) != 0u {
        let mr = sample_slot(mr_texture, mr_sampler, m, 1u, in.uvs, fp);
        inputs.roughness = inputs.roughness * mr.g;
        inputs.metallic = inputs.metallic * mr.b;
    }
    inputs.occlusion = 1.0;
    if (bits & HAS_OCCLUSION) != 0u {
        let ao = sample_slot(occlusion_texture, occlusion_sampler, m, 3u, in.uvs, fp);
        inputs.occlusion = 1.0 + factors.w * (ao.r - 1.0);
    }
    inputs.emissive = materials[m].emissive.rgb;
    if (bits & HAS_EMISSIVE) != 0u {
        let e = sample_slot(emissive_texture, emissive_sampler, m, 4u, in.uvs, fp);
        inputs.emissive = inputs.emissive * e.rgb;
    }
    var n = normalize_or_zero(in.normal) * facing;
    if (bits & HAS_NORMAL) != 0u && in.ids.y == 1u {
        let texel = sample_slot(normal_texture, normal_sampler, m, 2u, in.uvs, fp);
        let handedness = select(1.0, -1.0, in.tangent.w < 0.0);
        let t = normalize_or_zero(in.tangent.xyz - n * dot(n, in.tangent.xyz));
        let b = cross(n, t) * handedness;
        let mapped = (texel.rgb * 2.0 - vec3<f32>(1.0)) * vec3<f32>(factors.z, factors.z, 1.0);
        let bent = t * mapped.x + b * mapped.y + n * mapped.z;
        if dot(bent, bent) > 0.0 {
            n = normalize(bent);
        }
    }
    return shade_pbr(inputs, in.world, n, view_vector(in.world));
}

// `Fog::apply`: the color seen through the fog at `p`, by its distance from the eye.
fn fog(rgb: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    let falloff = u32(frame.fog.x);
    if falloff == 0u {
        return rgb;
    }
    let d = length(p - frame.eye.xyz);
    var f: f32;
    if falloff == 1u {
        f = (frame.fog.z - d) / (frame.fog.z - frame.fog.y);
    } else if falloff == 2u {
        f = exp(-(frame.fog.y * d));
    } else {
        let x = frame.fog.y * d;
        f = exp(-(x * x));
    }
    f = clamp(f, 0.0, 1.0);
    return rgb * f + frame.fog_color.rgb * (1.0 - f);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Base color × vertex color × base texture (`DrawInputs::base_color`).
    let untextured = in.base_color * in.color;
    var fp: Footprint;
    if TEXTURED || SHADING == 4u {
        fp.dx = dpdxFine(in.uvs);
        fp.dy = dpdyFine(in.uvs);
    }
    var texel = vec4<f32>(1.0);
    if TEXTURED {
        let uv = mapped_uv(in.base_scale_offset, in.base_rotation, in.uvs);
        let dx = mapped_duv(in.base_scale_offset, in.base_rotation, fp.dx);
        let dy = mapped_duv(in.base_scale_offset, in.base_rotation, fp.dy);
        texel = textureSampleGrad(base_texture, base_sampler, uv, dx, dy);
    }
    let base = untextured * texel;
    if ALPHA_MODE == 1u && base.a < in.base_rotation.w {
        discard;
    }
    let facing = select(-1.0, 1.0, front);
    var rgb: vec3<f32>;
    if SHADING == 4u {
        rgb = metallic_roughness(in, base.rgb, facing, fp);
    } else {
        var lit: Lighting;
        if SHADING == 3u {
            lit.diffuse = vec3<f32>(1.0);
            lit.specular = vec3<f32>(0.0);
        } else if SHADING == 1u {
            lit.diffuse = in.gouraud_diffuse;
            lit.specular = in.gouraud_specular;
        } else if SHADING == 0u {
            let n = in.flat_normal * facing;
            lit = light_point(in.coeffs, in.flat_centroid, n, view_vector(in.flat_centroid));
        } else {
            let n = normalize_or_zero(in.normal);
            lit = light_point(in.coeffs, in.world, n * facing, view_vector(in.world));
        }
        // Shading's `base · diffuse`, then Texturing's `· texture + specular`.
        rgb = untextured.rgb * lit.diffuse * texel.rgb + lit.specular;
    }
    // Opaque and masked surfaces are opaque; blended ones keep their alpha for the blend.
    var alpha = 1.0;
    if ALPHA_MODE == 2u {
        alpha = base.a;
    }
    return vec4<f32>(fog(rgb, in.world), alpha);
}
