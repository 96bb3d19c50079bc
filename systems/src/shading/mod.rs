//! Stage **Shading**: the lighting equation for every visible pixel, once (deferred over the
//! visibility buffer). Ambient + Lambert diffuse + Phong or Blinn-Phong specular, for any
//! number of directional, point and spot lights; evaluated per face (Flat), per vertex and
//! interpolated (Gouraud) or per pixel with interpolated normals (Phong); and glTF's
//! metallic-roughness BRDF ([`pbr`]), whose material textures are inputs to the lighting and
//! are therefore sampled here rather than in Texturing.

pub mod edges;
pub mod fog;
pub mod ibl;
pub mod lanes;
pub mod pbr;
pub mod shadows;

use crate::ROWS_PER_TASK;
use crate::surface::{DrawAssets, DrawInputs, Surface, surface_of};
use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, Corners, FrameErrors, NO_TRIANGLE, ProjectedGeometry, RenderStats,
    RowSpan, View, VisibilityBuffer,
};
use limner_engine::{
    AmbientLight, GlobalTransform, Light, LightKind, Material, Mesh, ShadingModel, SpecularModel,
    Topology, WorkerPool,
};
use limner_engine::{Profiler, Stage};
use rayon::prelude::*;
pub use shadows::{ShadowInputs, ShadowLookup};
use wide::{CmpEq, i32x4};

/// A light prepared for shading: world-space position/direction and radiance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// What kind of falloff applies.
    pub kind: PreparedKind,
    /// `color · intensity`.
    pub radiance: Vec3,
    /// Its shadow: an index into the frame's `ShadowViews::lights` (`None`: unshadowed).
    pub shadow: Option<u32>,
}

/// Kind-specific geometry of a [`LightSample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PreparedKind {
    /// Unit vector from surfaces towards the light.
    Directional { to_light: Vec3 },
    /// Position and range.
    Point { position: Vec3, range: f32 },
    /// Position, unit spot direction, range and the cosines of the cone angles.
    Spot {
        position: Vec3,
        direction: Vec3,
        range: f32,
        cos_inner: f32,
        cos_outer: f32,
    },
}

/// Smooth range window times inverse-square falloff: `clamp(1 − (d/r)⁴, 0, 1)² / d²`
/// (the curve glTF's KHR_lights_punctual recommends).
#[inline]
pub fn distance_attenuation(distance: f32, range: f32) -> f32 {
    let ratio = distance / range;
    let window = (1.0 - ratio * ratio * ratio * ratio).clamp(0.0, 1.0);
    window * window / (distance * distance).max(1e-8)
}

/// Smooth cone falloff between the outer and inner angles.
#[inline]
pub fn spot_attenuation(cos_angle: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let t = ((cos_angle - cos_outer) / (cos_inner - cos_outer).max(1e-6)).clamp(0.0, 1.0);
    t * t
}

impl LightSample {
    /// Prepares a light at the given world transform.
    pub fn new(light: &Light, global: &GlobalTransform) -> Self {
        let position = global.translation();
        let direction = global.forward();
        let kind = match light.kind {
            LightKind::Directional => PreparedKind::Directional {
                to_light: -direction,
            },
            LightKind::Point { range } => PreparedKind::Point { position, range },
            LightKind::Spot {
                range,
                inner_angle,
                outer_angle,
            } => PreparedKind::Spot {
                position,
                direction,
                range,
                cos_inner: inner_angle.cos(),
                cos_outer: outer_angle.cos(),
            },
        };
        Self {
            kind,
            radiance: light.color * light.intensity,
            shadow: None,
        }
    }

    /// The unit direction from `p` towards the light and the radiance arriving at `p`.
    #[inline]
    pub fn incidence(&self, p: Vec3) -> Option<(Vec3, Vec3)> {
        match self.kind {
            PreparedKind::Directional { to_light } => Some((to_light, self.radiance)),
            PreparedKind::Point { position, range } => {
                let d = position - p;
                let dist = d.length();
                let l = d.try_normalize()?;
                Some((l, self.radiance * distance_attenuation(dist, range)))
            }
            PreparedKind::Spot {
                position,
                direction,
                range,
                cos_inner,
                cos_outer,
            } => {
                let d = position - p;
                let dist = d.length();
                let l = d.try_normalize()?;
                let cone = spot_attenuation((-l).dot(direction), cos_inner, cos_outer);
                Some((l, self.radiance * distance_attenuation(dist, range) * cone))
            }
        }
    }
}

/// Light at a surface point: `diffuse` multiplies the surface color, `specular` adds to it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lighting {
    /// `k_a · ambient + Σ k_d · max(N·L, 0) · radiance`.
    pub diffuse: Vec3,
    /// `Σ k_s · radiance · spec(N, L, V)` where `N·L > 0`.
    pub specular: Vec3,
}

impl std::ops::Mul<f32> for Lighting {
    type Output = Lighting;
    fn mul(self, k: f32) -> Lighting {
        Lighting {
            diffuse: self.diffuse * k,
            specular: self.specular * k,
        }
    }
}

impl std::ops::Add for Lighting {
    type Output = Lighting;
    fn add(self, o: Lighting) -> Lighting {
        Lighting {
            diffuse: self.diffuse + o.diffuse,
            specular: self.specular + o.specular,
        }
    }
}

/// The lights that reach point `p` from above its surface (unit normal `n`): for each, the
/// unit direction to it, the radiance arriving (less what its shadow holds back) and
/// `N·L > 0`.
#[inline]
pub fn lights_above<'a>(
    lights: &'a [LightSample],
    shadows: &'a ShadowLookup<'a>,
    p: Vec3,
    n: Vec3,
) -> impl Iterator<Item = (Vec3, Vec3, f32)> + 'a {
    lights.iter().filter_map(move |light| {
        let (l, radiance) = light.incidence(p)?;
        let n_dot_l = n.dot(l);
        if n_dot_l.is_nan() || n_dot_l <= 0.0 {
            return None;
        }
        match light.shadow {
            None => Some((l, radiance, n_dot_l)),
            Some(shadow) => {
                let visible = shadows.visibility(shadow, p, n, l);
                (visible > 0.0).then_some((l, radiance * visible, n_dot_l))
            }
        }
    })
}

/// The lighting equation at point `p` with unit normal `n`, unit direction to the viewer `v`.
#[inline]
pub fn light_point(
    material: &Material,
    ambient: Vec3,
    lights: &[LightSample],
    shadows: &ShadowLookup,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Lighting {
    let mut diffuse = ambient * material.ambient;
    let mut specular = Vec3::ZERO;
    for (l, radiance, n_dot_l) in lights_above(lights, shadows, p, n) {
        diffuse += radiance * (material.diffuse * n_dot_l);
        if material.specular > 0.0 {
            let term = match material.specular_model {
                SpecularModel::Phong => {
                    let r = 2.0 * n_dot_l * n - l; // l reflected about n
                    r.dot(v).max(0.0)
                }
                SpecularModel::BlinnPhong => {
                    // N·H for H = (L + V) / |L + V|: the dot taken before the division by
                    // the length (one product per pixel instead of three).
                    let half = l + v;
                    let rcp = half.length_recip();
                    if rcp.is_finite() && rcp > 0.0 {
                        (n.dot(half) * rcp).max(0.0)
                    } else {
                        0.0
                    }
                }
            };
            specular += radiance * (material.specular * specular_power(term, material.shininess));
        }
    }
    Lighting { diffuse, specular }
}

/// `term^shininess`; whole exponents up to 256 (the common case) by repeated squaring,
/// which is several times cheaper than `powf`.
#[inline]
pub fn specular_power(term: f32, shininess: f32) -> f32 {
    match whole_exponent(shininess) {
        Some(n) => whole_power(term, n, 1.0),
        None => term.powf(shininess),
    }
}

/// `shininess` as a whole exponent up to 256, the case [`whole_power`] takes.
#[inline]
pub fn whole_exponent(shininess: f32) -> Option<u32> {
    // `as` conversions, not `fract()`: without SSE4.1 `trunc` is a libm call per pixel.
    ((0.0..=256.0).contains(&shininess) && (shininess as u32) as f32 == shininess)
        .then_some(shininess as u32)
}

/// `base^n` by repeated squaring, for scalars and SIMD lanes alike (the same
/// multiplications in the same order).
#[inline(always)]
pub fn whole_power<T: Copy + std::ops::MulAssign>(mut base: T, mut n: u32, one: T) -> T {
    let mut acc = one;
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        n >>= 1;
        // No square past the highest bit: unused, and for small bases it is a subnormal
        // number, which this hardware computes many times slower.
        if n > 0 {
            base *= base;
        }
    }
    acc
}

/// The frame's prepared lights, written by Shading and read again by the blend pass
/// (which shades transparent fragments after Texturing).
#[derive(Resource, Debug, Default, Clone)]
pub struct LightingInputs {
    /// Valid lights, in entity order.
    pub lights: Vec<LightSample>,
    /// Ambient radiance of the classic models (`color · intensity`, plus the environment's
    /// mean radiance when there is one).
    pub ambient: Vec3,
    /// Ambient radiance of the metallic-roughness model (`AmbientLight` only: the
    /// environment lights it through [`ibl`]).
    pub pbr_ambient: Vec3,
    /// The frame's image-based light ([`limner_engine::Environment`]), prefiltered.
    pub environment: Option<ibl::EnvironmentLighting>,
    /// Gouraud lighting per world vertex (empty when no draw is Gouraud; only the Gouraud
    /// draws' vertices are filled).
    pub vertex_lighting: Vec<Lighting>,
}

/// Prepared triangles each worker keeps, direct-mapped by id: enough that a triangle met
/// again one row later is still there when a 1080p row shows about a thousand of them
/// (512 slots cost 6 % of the 102 400-triangle frame in re-preparation).
const PREPARED_SLOTS: usize = 2048;

/// Prepared-triangle slots of every worker thread, kept between frames: a new set per rayon
/// job cost about 27 allocations and fills of ≈ 430 KB per 1080p frame.
#[derive(Default)]
pub struct PreparedCache {
    /// By rayon thread index; each locked only by its own thread (never contended).
    workers: Vec<std::sync::Mutex<WorkerSlots>>,
    /// Frames shaded so far: slots filled in another frame are stale (ids are per frame).
    frame: u64,
}

/// One worker's prepared triangles, direct-mapped by id.
#[derive(Default)]
pub struct WorkerSlots {
    slots: Vec<TriangleShader>,
    /// The frame each slot was filled in: one from another frame is stale (emptying all the
    /// slots every frame instead wrote ≈ 400 KB per worker).
    filled_in: Vec<u64>,
}

impl WorkerSlots {
    /// The slots for frame `frame` (allocated on first use).
    fn for_frame(&mut self, frame: u64) -> FrameSlots<'_> {
        if self.slots.len() != PREPARED_SLOTS {
            self.slots = vec![TriangleShader::EMPTY; PREPARED_SLOTS];
            self.filled_in = vec![0; PREPARED_SLOTS];
        }
        FrameSlots {
            frame,
            slots: &mut self.slots,
            filled_in: &mut self.filled_in,
        }
    }
}

/// A worker's slots in one frame.
struct FrameSlots<'a> {
    /// The frame (from 1 on: 0 marks a slot never filled).
    frame: u64,
    slots: &'a mut [TriangleShader],
    filled_in: &'a mut [u64],
}

impl FrameSlots<'_> {
    /// Triangle `id` prepared, by `prepare` if its slot holds another triangle or was filled
    /// in an earlier frame.
    #[inline(always)]
    fn get(&mut self, id: u32, prepare: impl FnOnce(&mut TriangleShader)) -> &TriangleShader {
        let k = id as usize % PREPARED_SLOTS;
        let slot = &mut self.slots[k];
        if slot.id != id || self.filled_in[k] != self.frame {
            prepare(slot);
            self.filled_in[k] = self.frame;
        }
        slot
    }
}

/// The color of a pixel no texture changes: base color × diffuse light plus specular light,
/// covering the pixel fully (blended surfaces are composed over it later, by the blend pass).
#[inline]
pub fn lit_color(diffuse: Vec4, specular: Vec3) -> Vec4 {
    (diffuse + specular.extend(0.0)).truncate().extend(1.0)
}

/// Where one worker's shaded pixels go: its rows of the [`ColorBuffer`].
pub struct ShadedPixels<'a> {
    /// [`ColorBuffer::color`] rows.
    pub color: &'a mut [Vec4],
}

impl ShadedPixels<'_> {
    /// Writes pixel `i`'s lit color.
    #[inline(always)]
    pub fn put(&mut self, i: usize, diffuse: Vec4, specular: Vec3) {
        self.color[i] = lit_color(diffuse, specular);
    }
}

/// Shades every pixel of the visibility buffer into the [`ColorBuffer`]: the surface's
/// final color, its material's textures applied (the clear color where nothing was drawn).
#[allow(clippy::too_many_arguments)]
pub fn shade_pixels(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    view: Res<ActiveView>,
    vis: Res<VisibilityBuffer>,
    geometry: Res<ProjectedGeometry>,
    assets: DrawAssets,
    ambient: Res<AmbientLight>,
    lights: Query<(Entity, &Light, &GlobalTransform)>,
    shadow_maps: ShadowInputs,
    mut color: ResMut<ColorBuffer>,
    mut stats: ResMut<RenderStats>,
    mut errors: ResMut<FrameErrors>,
    mut scratch: ResMut<LightingInputs>,
    mut cache: Local<PreparedCache>,
    mut environment: ibl::EnvironmentInputs,
    mut sorted_lights: Local<Vec<(Entity, &'static Light, &'static GlobalTransform)>>,
) {
    let out = &mut *color;
    let clear = view
        .0
        .map_or(Vec4::new(0.0, 0.0, 0.0, 1.0), |v| v.clear_color);
    out.prepare(vis.width, vis.height, clear);
    let Some(view) = view.0 else {
        let width = vis.width as usize;
        for (row, span) in out.spans.iter_mut().enumerate() {
            out.color[row * width..][span.range()].fill(clear);
            *span = RowSpan::EMPTY;
        }
        return;
    };
    let scratch = &mut *scratch;

    scratch.lights.clear();
    // Last frame's allocation (crate::recycle), refilled.
    let mut sorted: Vec<(Entity, &Light, &GlobalTransform)> =
        crate::recycle::recycle(std::mem::take(&mut *sorted_lights));
    sorted.extend(lights.iter());
    sorted.sort_unstable_by_key(|(e, _, _)| *e); // a fixed order keeps sums bit-identical
    for &(entity, light, global) in &sorted {
        match light.validate() {
            Ok(()) if global.is_finite() => scratch.lights.push(LightSample {
                shadow: shadow_maps.views.of(entity),
                ..LightSample::new(light, global)
            }),
            Ok(()) => errors.push(limner_engine::LimnerError::NonFiniteTransform {
                entity: format!("{entity}"),
            }),
            Err(e) => errors.push(e),
        }
    }
    *sorted_lights = crate::recycle::recycle(sorted);
    let draws = assets.inputs();
    let mut ambient = ambient.color * ambient.intensity;
    scratch.pbr_ambient = ambient;
    scratch.environment = environment.lighting().unwrap_or_else(|e| {
        errors.push(e);
        None
    });
    if let Some(env) = &scratch.environment {
        ambient += env.map.mean * env.intensity;
    }
    scratch.ambient = ambient;
    let background = scratch
        .environment
        .as_ref()
        .filter(|env| env.background)
        .map(|env| Background::new(env, &view));
    let shadows = shadow_maps.lookup(&view);

    // Gouraud: light every vertex of Gouraud draws once.
    // Sized only when some draw is Gouraud: at a million vertices the fill alone costs ~1 ms.
    scratch.vertex_lighting.clear();
    if draws
        .iter()
        .any(|d| d.material.shading == ShadingModel::Gouraud)
    {
        scratch
            .vertex_lighting
            .resize(geometry.world_positions.len(), Lighting::default());
    }
    for (d, record) in geometry.draws.iter().enumerate() {
        if draws[d].material.shading != ShadingModel::Gouraud {
            continue;
        }
        let Some(mesh) = draws[d].mesh else {
            continue;
        };
        let first = record.first_vertex as usize;
        for i in first..first + mesh.positions().len() {
            let p = geometry.world_positions[i];
            let nrm = geometry.world_normals[i];
            let v = view_vector(&view, p);
            scratch.vertex_lighting[i] = light_point(
                draws[d].material,
                ambient,
                &scratch.lights,
                &shadows,
                p,
                nrm,
                v,
            );
        }
    }

    let ctx = ShadeContext {
        view: &view,
        geometry: &geometry,
        draws: &draws,
        lighting: scratch,
        shadows,
    };
    let width = vis.width as usize;
    let vis = &*vis;
    let chunk = width * ROWS_PER_TASK;
    let cache = &mut *cache;
    cache.frame += 1;
    if cache.workers.len() < pool.threads() {
        cache.workers.resize_with(pool.threads(), Default::default);
    }
    let cache = &*cache;
    let (count, samples): (u64, u64) = pool.install(|| {
        out.color
            .par_chunks_mut(chunk)
            .zip(out.spans.par_chunks_mut(ROWS_PER_TASK))
            .enumerate()
            .map(|(task, (color, spans))| {
                let _timing = profiler.task(Stage::Shading);
                // Prepared triangles are kept per worker thread: a triangle spans
                // several rows, and often several tasks.
                let mut own = WorkerSlots::default();
                let mut held = rayon::current_thread_index()
                    .and_then(|i| cache.workers.get(i))
                    .map(|m| m.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
                let worker = held.as_deref_mut().unwrap_or(&mut own);
                let mut prepared = worker.for_frame(cache.frame);
                let first = task * chunk;
                let (mut count, mut samples) = (0, 0);
                let ids = &vis.triangle[first..first + color.len()];
                let barys = &vis.barycentrics[first..first + color.len()];
                let scene = ctx.phong_scene();
                let mut batch = lanes::PhongBatch::default();
                let mut out = ShadedPixels { color };
                // Only the columns of each row that Rasterization drew.
                let drawn_rows = &vis.spans[task * ROWS_PER_TASK..][..spans.len()];
                for (row, (span, &drawn)) in spans.iter_mut().zip(drawn_rows).enumerate() {
                    // With the environment as background every column of the viewport is
                    // drawn.
                    let y = (task * ROWS_PER_TASK + row) as u32;
                    let drawn = match &background {
                        Some(bg) => bg.columns(y).union(drawn),
                        None => drawn,
                    };
                    // Of the columns the last frame drew, the rest goes back to clear.
                    for stale in span.outside(drawn) {
                        out.color[row * width..][stale].fill(clear);
                    }
                    *span = drawn;
                    let range = drawn.range();
                    let (start, end) = (row * width + range.start, row * width + range.end);
                    let mut k = start;
                    while k < end {
                        let id = ids[k];
                        if id == NO_TRIANGLE {
                            // A gap between surfaces: the clear color (or the background),
                            // run by run.
                            let run = k + run_length(&ids[k..end], id);
                            match &background {
                                Some(bg) => {
                                    for (i, c) in out.color[k..run].iter_mut().enumerate() {
                                        let x = (k - row * width + i) as u32;
                                        *c = bg.at(x, y);
                                    }
                                }
                                None => out.color[k..run].fill(clear),
                            }
                            k = run;
                            continue;
                        }
                        // Neighbouring pixels mostly show the same triangle: prepare it
                        // once and shade the whole run together.
                        let run = k + run_length(&ids[k..end], id);
                        let triangle = prepared.get(id, |slot| ctx.prepare(id, slot));
                        samples += ctx.shade_run(
                            &scene,
                            triangle,
                            &barys[k..run],
                            k,
                            &mut batch,
                            &mut out,
                        );
                        count += (run - k) as u64;
                        k = run;
                    }
                }
                batch.flush(&scene, &mut out);
                (count, samples)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    stats.pixels_shaded += count;
    stats.texture_samples += samples;
    if vis.samples.count > 1 {
        let (count, samples) =
            pool.install(|| edges::shade_edge_pixels(&ctx, vis, out, clear, &profiler));
        stats.pixels_shaded += count;
        stats.texture_samples += samples;
    }
}

/// The environment drawn behind the surfaces: each viewport pixel's view ray, unprojected
/// from its center (`shader.wgsl`'s `fs_background` does the same).
struct Background<'a> {
    env: &'a ibl::EnvironmentLighting,
    inverse: glam::Mat4,
    viewport: limner_engine::Viewport,
}

impl<'a> Background<'a> {
    fn new(env: &'a ibl::EnvironmentLighting, view: &View) -> Self {
        Self {
            env,
            inverse: view.view_projection.inverse(),
            viewport: view.viewport,
        }
    }

    /// The viewport's columns in row `y` (none outside it).
    fn columns(&self, y: u32) -> RowSpan {
        let vp = self.viewport;
        if y < vp.y || y >= vp.y + vp.height {
            return RowSpan::EMPTY;
        }
        RowSpan::between(vp.x, vp.x + vp.width)
    }

    /// The environment's radiance seen through pixel `(x, y)`.
    #[inline]
    fn at(&self, x: u32, y: u32) -> Vec4 {
        let vp = self.viewport;
        let ndc_x = (x as f32 + 0.5 - vp.x as f32) / vp.width as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 + 0.5 - vp.y as f32) / vp.height as f32 * 2.0;
        let near = self.inverse * Vec4::new(ndc_x, ndc_y, 0.0, 1.0);
        let mid = self.inverse * Vec4::new(ndc_x, ndc_y, 0.5, 1.0);
        let d = (mid.truncate() / mid.w - near.truncate() / near.w).normalize_or(Vec3::NEG_Z);
        self.env.background(d).extend(1.0)
    }
}

/// How many ids from the first on equal `id`: compared sixteen at a time, four per
/// compare and mask (instead of a branch per pixel, mispredicted at every run's end; most
/// runs end within the first sixteen, found with one branch).
#[inline(always)]
fn run_length(ids: &[u32], id: u32) -> usize {
    let wanted = i32x4::splat(id as i32);
    let equal = |quad: &[u32]| {
        let quad: [u32; 4] = quad[..4].try_into().expect("four ids");
        i32x4::from(quad.map(|i| i as i32))
            .cmp_eq(wanted)
            .move_mask() as u32
    };
    let mut n = 0;
    while ids.len() - n >= 16 {
        let at = &ids[n..n + 16];
        let mask = equal(at) | equal(&at[4..]) << 4 | equal(&at[8..]) << 8 | equal(&at[12..]) << 12;
        if mask != 0xffff {
            return n + (!mask).trailing_zeros() as usize;
        }
        n += 16;
    }
    let mut quads = ids[n..].chunks_exact(4);
    for quad in &mut quads {
        let mask = equal(quad);
        if mask != 0b1111 {
            return n + (!mask).trailing_zeros() as usize;
        }
        n += 4;
    }
    let rest = quads.remainder();
    n + rest.iter().position(|&i| i != id).unwrap_or(rest.len())
}

/// Unit vector from `p` towards the viewer.
#[inline]
fn view_vector(view: &View, p: Vec3) -> Vec3 {
    if view.orthographic {
        -view.forward
    } else {
        (view.eye - p).normalize_or(-view.forward)
    }
}

/// One shaded surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadedPoint {
    /// Base color × diffuse light (without the base texture, which
    /// [`ShadeContext::surface_color`] applies), or for metallic-roughness materials the
    /// final color (their textures are already applied).
    pub diffuse: Vec4,
    /// Light added on top.
    pub specular: Vec3,
    /// Texel reads made.
    pub texture_samples: u64,
}

impl ShadedPoint {
    /// Nothing to shade (the draw's mesh is missing).
    pub const NONE: ShadedPoint = ShadedPoint {
        diffuse: Vec4::ZERO,
        specular: Vec3::ZERO,
        texture_samples: 0,
    };
}

/// What shading one pixel needs, borrowed for the frame.
pub struct ShadeContext<'a> {
    /// The camera.
    pub view: &'a View,
    /// The frame's geometry.
    pub geometry: &'a ProjectedGeometry,
    /// Per-draw mesh, material and textures.
    pub draws: &'a [DrawInputs<'a>],
    /// Lights.
    pub lighting: &'a LightingInputs,
    /// The shadow maps the lights' shadows are looked up in.
    pub shadows: ShadowLookup<'a>,
}

/// A screen triangle prepared for shading: its attributes at the three screen vertices
/// (clipping weights and world transforms already applied), so that each covered pixel
/// only interpolates with its barycentrics. Consecutive pixels of one triangle reuse it.
#[derive(Debug, Clone, Copy)]
pub struct TriangleShader {
    /// The screen triangle ([`NO_TRIANGLE`] while unused).
    pub id: u32,
    draw: u32,
    /// A base-color texture scales its diffuse light ([`DrawInputs::applied_texture`]).
    textured: bool,
    base: BaseColor,
    kind: ShaderKind,
}

/// A triangle's base color (material color × vertex colors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseColor {
    /// The same at all three corners (always so without vertex colors): the color of every
    /// pixel, exactly, with no interpolation.
    Uniform(Vec4),
    /// At the screen corners, interpolated per pixel.
    Corners([Vec4; 3]),
}

impl BaseColor {
    /// The base color of corners `c`, uniform when they are equal.
    #[inline]
    pub fn of(c: [Vec4; 3]) -> Self {
        if c[0] == c[1] && c[1] == c[2] {
            BaseColor::Uniform(c[0])
        } else {
            BaseColor::Corners(c)
        }
    }

    /// The base color at perspective-correct barycentrics `(b1, b2)`.
    #[inline(always)]
    pub fn at(&self, b: [f32; 2]) -> Vec4 {
        match self {
            BaseColor::Uniform(c) => *c,
            BaseColor::Corners(c) => blend3(c, b),
        }
    }
}

impl TriangleShader {
    /// A slot no triangle is prepared in.
    pub const EMPTY: TriangleShader = TriangleShader {
        id: NO_TRIANGLE,
        draw: 0,
        textured: false,
        base: BaseColor::Uniform(Vec4::ZERO),
        kind: ShaderKind::Missing,
    };
}

#[derive(Debug, Clone, Copy)]
enum ShaderKind {
    /// Base color only.
    Unlit,
    /// One lighting result for the whole triangle.
    Flat(Lighting),
    /// Lighting at the screen vertices, interpolated.
    Gouraud([Lighting; 3]),
    /// World position and normal (facing the viewer) over the screen triangle, `w` = 0: four
    /// lanes interpolate them at once, and the lanes kernel transposes them.
    Phong {
        p: Interpolant,
        n: Interpolant,
        /// The material's constants, read once per triangle rather than per run.
        params: lanes::PhongParams,
    },
    /// Metallic-roughness: textures need the mesh surface, rebuilt per pixel.
    MetallicRoughness,
    /// The draw's mesh is missing.
    Missing,
}

/// An attribute over a screen triangle as its value at corner 0 and its changes towards
/// corners 1 and 2: at barycentrics `(b₁, b₂)` it is `origin + Δ₁·b₁ + Δ₂·b₂`, two products
/// per component where the corners' weighted sum takes three (and `b₀`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interpolant {
    /// The value at corner 0.
    pub origin: Vec4,
    /// Corner 1's value minus corner 0's.
    pub d1: Vec4,
    /// Corner 2's value minus corner 0's.
    pub d2: Vec4,
}

impl Interpolant {
    /// The attribute with these values at the three corners.
    #[inline]
    pub fn of([c0, c1, c2]: [Vec4; 3]) -> Self {
        Self {
            origin: c0,
            d1: c1 - c0,
            d2: c2 - c0,
        }
    }

    /// The value at barycentrics `(b1, b2)` of corners 1 and 2.
    #[inline(always)]
    pub fn at(&self, [b1, b2]: [f32; 2]) -> Vec4 {
        self.origin + self.d1 * b1 + self.d2 * b2
    }
}

/// A vertex attribute at a screen triangle's corners, from its values at the source
/// triangle's vertices: the same or swapped order for unclipped triangles (no arithmetic),
/// the clip weights for clipped ones.
#[inline]
fn at_corners<T>(geometry: &ProjectedGeometry, corners: Corners, values: [T; 3]) -> [T; 3]
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    match corners {
        Corners::Same => values,
        Corners::Swapped => [values[0], values[2], values[1]],
        Corners::Clipped(i) => geometry.clip_weights[i as usize]
            .map(|w| values[0] * w.x + values[1] * w.y + values[2] * w.z),
    }
}

#[inline]
fn blend3<T>(values: &[T; 3], [b1, b2]: [f32; 2]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    values[0] * (1.0 - b1 - b2) + values[1] * b1 + values[2] * b2
}

impl ShadeContext<'_> {
    /// Prepares screen triangle `id` for shading.
    pub fn triangle(&self, id: u32) -> TriangleShader {
        let mut shader = TriangleShader::EMPTY;
        self.prepare(id, &mut shader);
        shader
    }

    /// Prepares screen triangle `id` for shading into `shader`, field by field: a
    /// triangle built elsewhere and moved in would be copied by a call to `memcpy` (its
    /// ≈ 190 bytes), once for nearly every pixel of a million-triangle frame.
    #[inline(always)]
    pub fn prepare(&self, id: u32, shader: &mut TriangleShader) {
        let source = &self.geometry.sources[id as usize];
        let d = source.draw as usize;
        let inputs = &self.draws[d];
        let material = inputs.material;
        let record = &self.geometry.draws[d];
        shader.id = id;
        shader.draw = source.draw;
        shader.textured = inputs.applied_texture().is_some();
        shader.base = BaseColor::Uniform(material.base_color);
        let Some(mesh) = inputs.mesh else {
            shader.kind = ShaderKind::Missing;
            return;
        };
        let corners = |values| at_corners(self.geometry, source.corners, values);
        let t = source.triangle as usize * 3;
        let vertices = [0, 1, 2].map(|k| mesh.indices()[t + k]);
        let world = vertices.map(|i| (i + record.first_vertex) as usize);
        if let Some(colors) = mesh.colors() {
            let c = corners(vertices.map(|i| colors[i as usize]));
            shader.base = BaseColor::of(c.map(|c| material.base_color * c));
        }
        let facing = if source.back_facing { -1.0 } else { 1.0 };
        let (lights, ambient) = (&self.lighting.lights, self.lighting.ambient);
        let positions = world.map(|i| self.geometry.world_positions[i]);
        shader.kind = match material.shading {
            ShadingModel::MetallicRoughness => ShaderKind::MetallicRoughness,
            ShadingModel::Unlit => ShaderKind::Unlit,
            ShadingModel::Gouraud => ShaderKind::Gouraud(at_corners(
                self.geometry,
                source.corners,
                world.map(|i| self.lighting.vertex_lighting[i]),
            )),
            // Lines and points have no face: the first vertex's normal and position.
            ShadingModel::Flat if mesh.topology() != Topology::Triangles => {
                let (p, n) = (positions[0], self.geometry.world_normals[world[0]]);
                ShaderKind::Flat(light_point(
                    material,
                    ambient,
                    lights,
                    &self.shadows,
                    p,
                    n,
                    view_vector(self.view, p),
                ))
            }
            ShadingModel::Flat => {
                let [a, b, c] = positions;
                let outward = if record.mirrored { -1.0 } else { 1.0 };
                let n = (b - a).cross(c - a).normalize_or_zero() * (facing * outward);
                let centroid = (a + b + c) / 3.0;
                let v = view_vector(self.view, centroid);
                ShaderKind::Flat(light_point(
                    material,
                    ambient,
                    lights,
                    &self.shadows,
                    centroid,
                    n,
                    v,
                ))
            }
            ShadingModel::Phong => ShaderKind::Phong {
                params: lanes::PhongParams::of(material),
                p: Interpolant::of(
                    at_corners(self.geometry, source.corners, positions).map(|p| p.extend(0.0)),
                ),
                n: Interpolant::of(
                    at_corners(
                        self.geometry,
                        source.corners,
                        world.map(|i| self.geometry.world_normals[i] * facing),
                    )
                    .map(|n| n.extend(0.0)),
                ),
            },
        };
    }

    /// The frame's lights and camera, as the [`lanes`] kernel takes them.
    pub fn phong_scene(&self) -> lanes::PhongScene<'_> {
        lanes::PhongScene::new(self.view, self.lighting.ambient, &self.lighting.lights)
            .with_shadows(self.shadows)
    }

    /// Shades a run of pixels of one prepared triangle: pixels `first..` of `out`, at
    /// barycentrics `bary`; returns the texel reads made. Phong pixels are lit in lanes:
    /// the run's whole blocks directly ([`lanes::shade_blocks`]), the rest gathered in
    /// `batch` and lit [`lanes::BATCH_LANES`] at a time (whatever triangle they belong to;
    /// the caller flushes the batch at the end); the others pixel by pixel.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn shade_run(
        &self,
        scene: &lanes::PhongScene,
        t: &TriangleShader,
        bary: &[[f32; 2]],
        first: usize,
        batch: &mut lanes::PhongBatch,
        out: &mut ShadedPixels,
    ) -> u64 {
        // Textured pixels are lit one by one below (the texture applied per pixel).
        if let ShaderKind::Phong { p, n, params } = &t.kind
            && !t.textured
        {
            let corners = lanes::PhongCorners {
                p,
                n,
                base: &t.base,
            };
            // Whole blocks of this run go straight to the lanes, even while the batch holds
            // pixels of earlier runs (pixels are lit independently, in any order); the rest
            // waits in the batch for pixels of the next runs.
            // Most runs of small triangles are shorter than a block.
            let done = if bary.len() >= lanes::BLOCK_LANES {
                lanes::shade_blocks(scene, params, &corners, bary, first, out)
            } else {
                0
            };
            let tail = &bary[done..];
            if !tail.is_empty() {
                batch.use_draw_params(scene, t.draw, params, out);
            }
            let at = first + bary.len() - tail.len();
            for (k, &b) in tail.iter().enumerate() {
                let point = (p.at(b), n.at(b), t.base.at(b));
                batch.push(scene, point, at + k, out);
            }
            return 0;
        }
        let mut samples = 0;
        for (k, &b) in bary.iter().enumerate() {
            if t.textured {
                let Some(surface) = surface_of(self.geometry, self.draws, t.id, b) else {
                    continue;
                };
                let (color, reads) = self.surface_color(t, b, &surface);
                // Opaque and alpha-tested surfaces cover the pixel fully; blended ones are
                // composed over this by the blend pass.
                out.color[first + k] = color.truncate().extend(1.0);
                samples += reads;
                continue;
            }
            let shaded = self.shade_triangle(t, b);
            out.put(first + k, shaded.diffuse, shaded.specular);
            samples += shaded.texture_samples;
        }
        samples
    }

    /// The linear RGBA color of a surface point of a prepared triangle: its lighting, then
    /// for the classic models its base-color texture (`diffuse · texture + specular`, what a
    /// forward renderer computes; metallic-roughness surfaces are textured while shaded).
    /// Also returns the texel reads made.
    #[inline]
    pub fn surface_color(
        &self,
        t: &TriangleShader,
        bary: [f32; 2],
        surface: &Surface,
    ) -> (Vec4, u64) {
        let shaded = self.shade_triangle(t, bary);
        let specular = shaded.specular.extend(0.0);
        match self.draws[surface.draw].applied_texture() {
            Some((slot, mesh)) => {
                let (texel, reads) = slot.sample(mesh, surface);
                (
                    shaded.diffuse * texel + specular,
                    shaded.texture_samples + reads,
                )
            }
            None => (shaded.diffuse + specular, shaded.texture_samples),
        }
    }

    /// Shades the point of a prepared triangle at perspective-correct barycentrics
    /// `(b1, b2)` of its screen vertices 1 and 2.
    #[inline]
    pub fn shade_triangle(&self, t: &TriangleShader, bary: [f32; 2]) -> ShadedPoint {
        let lighting = match t.kind {
            ShaderKind::Missing => {
                return ShadedPoint::NONE;
            }
            ShaderKind::MetallicRoughness => {
                return match surface_of(self.geometry, self.draws, t.id, bary) {
                    Some(surface) => self.shade(&surface),
                    None => ShadedPoint::NONE,
                };
            }
            ShaderKind::Unlit => Lighting {
                diffuse: Vec3::ONE,
                specular: Vec3::ZERO,
            },
            ShaderKind::Flat(lighting) => lighting,
            ShaderKind::Gouraud(corners) => blend3(&corners, bary),
            ShaderKind::Phong { p, n, .. } => {
                let material = self.draws[t.draw as usize].material;
                let p = p.at(bary).truncate();
                let n = n.at(bary).truncate().normalize_or_zero();
                let v = view_vector(self.view, p);
                light_point(
                    material,
                    self.lighting.ambient,
                    &self.lighting.lights,
                    &self.shadows,
                    p,
                    n,
                    v,
                )
            }
        };
        let base = t.base.at(bary);
        ShadedPoint {
            diffuse: (base.truncate() * lighting.diffuse).extend(base.w),
            specular: lighting.specular,
            texture_samples: 0,
        }
    }

    /// Shades one metallic-roughness surface point (its textures need the mesh surface).
    #[inline]
    pub fn shade(&self, s: &Surface) -> ShadedPoint {
        let inputs = &self.draws[s.draw];
        let Some(mesh) = inputs.mesh else {
            return ShadedPoint::NONE;
        };
        let record = &self.geometry.draws[s.draw];
        let first = record.first_vertex;
        let world = Surface {
            vertices: s.vertices.map(|i| i + first),
            ..*s
        };
        let facing = if s.back_facing { -1.0 } else { 1.0 };
        self.shade_metallic_roughness(inputs, mesh, s, &world, facing)
    }

    /// glTF metallic-roughness: textures sampled, normal mapped, BRDF evaluated.
    fn shade_metallic_roughness(
        &self,
        inputs: &DrawInputs,
        mesh: &Mesh,
        s: &Surface,
        world: &Surface,
        facing: f32,
    ) -> ShadedPoint {
        let material = inputs.material;
        let (base, mut samples) = inputs.base_color(mesh, s);
        let mut sample = |slot: &Option<crate::surface::ResolvedSlot>| {
            slot.as_ref().map(|slot| {
                let (texel, reads) = slot.sample(mesh, s);
                samples += reads;
                texel
            })
        };
        let (mut metallic, mut roughness) = (material.metallic, material.roughness);
        if let Some(mr) = sample(&inputs.metallic_roughness) {
            roughness *= mr.y;
            metallic *= mr.z;
        }
        let occlusion = sample(&inputs.occlusion)
            .map_or(1.0, |ao| 1.0 + material.occlusion_strength * (ao.x - 1.0));
        let mut emissive = material.emissive;
        if let Some(e) = sample(&inputs.emissive) {
            emissive *= e.truncate();
        }
        let normal_texel = sample(&inputs.normal);
        let p = world.interpolate(&self.geometry.world_positions);
        let mut n = world
            .interpolate(&self.geometry.world_normals)
            .normalize_or_zero()
            * facing;
        if let (Some(texel), Some(tangents)) = (normal_texel, mesh.tangents()) {
            let record = &self.geometry.draws[s.draw];
            let t = s.interpolate(tangents);
            let handedness = if t.w < 0.0 { -1.0 } else { 1.0 };
            let t = record.world.transform_vector3(t.truncate());
            let t = (t - n * n.dot(t)).normalize_or_zero();
            let b = n.cross(t) * handedness;
            let m = (texel.truncate() * 2.0 - Vec3::ONE)
                * Vec3::new(material.normal_scale, material.normal_scale, 1.0);
            n = (t * m.x + b * m.y + n * m.z).normalize_or(n);
        }
        let v = view_vector(self.view, p);
        let color = pbr::shade(
            &pbr::PbrInputs {
                base_color: base.truncate(),
                metallic,
                roughness,
                occlusion,
                emissive,
            },
            self.lighting.pbr_ambient,
            self.lighting.environment.as_ref(),
            &self.lighting.lights,
            &self.shadows,
            p,
            n,
            v,
        );
        ShadedPoint {
            diffuse: color.extend(base.w),
            specular: Vec3::ZERO,
            texture_samples: samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_length_counts_the_leading_equal_ids() {
        let mut rng = crate::test_support::Rng(0x2545_f491_4f6c_dd1d);
        for case in 0..2000 {
            // Runs of every length, ids that differ in one bit or all, NO_TRIANGLE among them.
            // Up to two whole probes of sixteen, then quads, then single ids.
            let len = rng.below(40) as usize;
            let id = [7, NO_TRIANGLE, 0x8000_0007][case % 3];
            let other = [id ^ 1, id ^ 0x8000_0000, 0][rng.below(3) as usize];
            let ids: Vec<u32> = (0..len)
                .map(|_| if rng.below(9) == 0 { other } else { id })
                .collect();
            let expected = ids.iter().position(|&i| i != id).unwrap_or(len);
            assert_eq!(run_length(&ids, id), expected, "{ids:?}");
        }
        assert_eq!(run_length(&[], 3), 0);
        assert_eq!(run_length(&[3; 9], 3), 9);
        assert_eq!(run_length(&[3; 35], 3), 35);
    }

    #[test]
    fn equal_corner_colors_are_one_exact_color() {
        let c = Vec4::new(0.1, 0.7, 0.3, 0.9);
        let uniform = BaseColor::of([c; 3]);
        assert_eq!(uniform, BaseColor::Uniform(c));
        let mut rng = crate::test_support::Rng(7);
        let mut blending_drifts = false;
        for _ in 0..1000 {
            let b1 = rng.unit();
            let b = [b1, (1.0 - b1) * rng.unit()];
            assert_eq!(uniform.at(b), c, "at {b:?}");
            blending_drifts |= blend3(&[c; 3], b) != c;
        }
        // What interpolating the equal corners would have given instead.
        assert!(blending_drifts);
        // Corners that differ in one channel, or are NaN, are interpolated.
        let other = Vec4::new(0.1, 0.7, 0.3, 1.0);
        assert_eq!(
            BaseColor::of([c, c, other]),
            BaseColor::Corners([c, c, other])
        );
        assert!(matches!(
            BaseColor::of([Vec4::NAN; 3]),
            BaseColor::Corners(_)
        ));
        let corners = BaseColor::Corners([c, other, other]);
        assert_eq!(
            corners.at([0.25, 0.5]),
            blend3(&[c, other, other], [0.25, 0.5])
        );
    }
}
