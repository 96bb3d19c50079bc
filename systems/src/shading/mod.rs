//! Stage **Shading**: the lighting equation for every visible pixel, once (deferred over the
//! visibility buffer). The lighting model itself (ambient + Lambert diffuse + Phong or
//! Blinn-Phong specular for any number of directional, point and spot lights, evaluated per
//! face, per vertex or per pixel; glTF's metallic-roughness BRDF with image-based light) is
//! [`crate::lighting`], shared with the blend pass. This stage's systems:
//! [`crate::lighting::prepare_lighting`] (the frame's lights), [`shade_pixels`] (every pixel
//! of the visibility buffer into the [`ColorBuffer`]: plain Phong pixels in blocks of a
//! row whichever triangles they show ([`lanes::shade_row`]), the others in runs of one
//! triangle; multisampled edge pixels in [`edges`]) and [`fog::fog_surfaces`]. Metallic-roughness
//! textures are inputs to the lighting and are therefore sampled here, not in Texturing.

pub mod edges;
pub mod fog;

use crate::ROWS_PER_TASK;
use crate::lighting::{
    LightingInputs, ShadeContext, ShadedPixels, ShadowInputs, TriangleShader, ibl, lanes,
};
use crate::surface::DrawAssets;
use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use limner_engine::pipeline::{
    ActiveView, ColorBuffer, NO_TRIANGLE, ProjectedGeometry, RenderStats, RowSpan, View,
    VisibilityBuffer,
};
use limner_engine::{Profiler, Stage, WorkerPool};
use rayon::prelude::*;

/// Prepared triangles each worker keeps, direct-mapped by id: enough that a triangle met
/// again one row later is still there when a 1080p row shows about a thousand of them
/// (512 slots cost 6 % of the 102 400-triangle frame in re-preparation). At 2048 that
/// frame still prepares 46 % more triangles than it shows (each sphere's front faces take
/// about 512 consecutive ids, so spheres four apart in submission order meet in the same
/// slots), but 8192 slots, which prepare only those, were no faster there and 5 % slower
/// at a million triangles (whose slots then no longer stay in the cache), and a two-way
/// set of 2048 cost more in lookups than it saved.
const PREPARED_SLOTS: usize = 2048;

/// Prepared triangles each worker keeps under 4× multisampling. The edge pixels' pass
/// meets a row's triangles about twice per pixel, so a triangle comes round again more
/// preparations later: at a million triangles 2048 slots prepared 587 k triangles for
/// 350 k distinct ones, and 8192 prepare 410 k. Shading with 8192 against 2048, one thread:
/// −4 % at a million triangles, −0.5 to −1 % at 102 400 and 10 000 (with one sample, 8192
/// cost 3.6 % more at a million). Two threads: −2 % at a million and +0.6 to +0.8 % at the
/// others in a calm hour, −11 / −4.5 / −1.3 % in a busy one (re-preparations go to memory,
/// which a busy neighbour makes slower). 1.7 MB per worker, against 0.4 MB. Powers of two:
/// a slot is found with a mask.
const PREPARED_SLOTS_MULTISAMPLED: usize = 8192;
const _: () =
    assert!(PREPARED_SLOTS.is_power_of_two() && PREPARED_SLOTS_MULTISAMPLED.is_power_of_two());

/// How many pixels past a run's end Shading prefetches the source record of the triangle
/// there (1M triangles: −6 to −10 % CPU time per frame).
const SOURCE_AHEAD: usize = 8;

/// Prepared-triangle slots of every worker thread, kept between frames: a new set per rayon
/// job cost about 27 allocations and fills of ≈ 430 KB per 1080p frame.
#[derive(Default)]
pub struct PreparedCache {
    /// By rayon thread index; each locked only by its own thread (never contended).
    workers: Vec<std::sync::Mutex<WorkerSlots>>,
    /// Frames shaded so far: slots filled in another frame are stale (ids are per frame).
    frame: u64,
    /// Slots per worker this frame ([`PREPARED_SLOTS`] or [`PREPARED_SLOTS_MULTISAMPLED`]).
    slots: usize,
}

impl PreparedCache {
    /// Runs `f` with the calling worker thread's slots for the frame being shaded (fresh
    /// ones on a thread outside the pool).
    pub(crate) fn with_slots<R>(&self, f: impl FnOnce(&mut FrameSlots<'_>) -> R) -> R {
        let mut own = WorkerSlots::default();
        let mut held = rayon::current_thread_index()
            .and_then(|i| self.workers.get(i))
            .map(|m| m.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
        let worker = held.as_deref_mut().unwrap_or(&mut own);
        f(&mut worker.for_frame(self.frame, self.slots))
    }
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
    /// `count` slots (a power of two) for frame `frame`, allocated on first use and when
    /// the count changes.
    fn for_frame(&mut self, frame: u64, count: usize) -> FrameSlots<'_> {
        debug_assert!(count.is_power_of_two());
        if self.slots.len() != count {
            self.slots = vec![TriangleShader::EMPTY; count];
            self.filled_in = vec![0; count];
        }
        FrameSlots {
            frame,
            slots: &mut self.slots,
            filled_in: &mut self.filled_in,
        }
    }
}

/// A worker's slots in one frame.
pub(crate) struct FrameSlots<'a> {
    /// The frame (from 1 on: 0 marks a slot never filled).
    frame: u64,
    slots: &'a mut [TriangleShader],
    filled_in: &'a mut [u64],
}

impl FrameSlots<'_> {
    /// Triangle `id` prepared, by `prepare` if its slot holds another triangle or was filled
    /// in an earlier frame.
    #[inline(always)]
    pub(crate) fn get(
        &mut self,
        id: u32,
        prepare: impl FnOnce(&mut TriangleShader),
    ) -> &TriangleShader {
        let k = id as usize & (self.slots.len() - 1);
        let slot = &mut self.slots[k];
        if slot.id != id || self.filled_in[k] != self.frame {
            prepare(slot);
            self.filled_in[k] = self.frame;
        }
        slot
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
    lighting: Res<LightingInputs>,
    shadow_maps: ShadowInputs,
    mut color: ResMut<ColorBuffer>,
    mut stats: ResMut<RenderStats>,
    mut cache: Local<PreparedCache>,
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
    let draws = assets.inputs();
    let background = lighting
        .environment
        .as_ref()
        .filter(|env| env.background)
        .map(|env| Background::new(env, &view));
    let shadows = shadow_maps.lookup(&view);
    // Row blocks need plain Phong draws, and the clear color behind the surfaces.
    let row_blocks = background.is_none()
        && draws.iter().any(|d| {
            d.material.shading == limner_engine::ShadingModel::Phong
                && d.applied_texture().is_none()
        });

    let ctx = ShadeContext {
        view: &view,
        geometry: &geometry,
        draws: &draws,
        lighting: &lighting,
        shadows,
    };
    let width = vis.width as usize;
    let vis = &*vis;
    let chunk = width * ROWS_PER_TASK;
    let cache = &mut *cache;
    cache.frame += 1;
    let slots = if vis.samples.count > 1 {
        PREPARED_SLOTS_MULTISAMPLED
    } else {
        PREPARED_SLOTS
    };
    if cache.workers.len() < pool.threads() || cache.slots != slots {
        // Every worker's slots at once (again when the sample count changes how many): a
        // worker that first shades after warm-up (on a busy machine one may not have run
        // yet) allocates nothing then.
        cache.slots = slots;
        if cache.workers.len() < pool.threads() {
            cache.workers.resize_with(pool.threads(), Default::default);
        }
        for worker in &mut cache.workers {
            let worker = worker.get_mut().unwrap_or_else(|p| p.into_inner());
            worker.for_frame(0, slots);
        }
    }
    let cache = &*cache;
    let (count, samples): (u64, u64) = pool.install(|| {
        out.color
            .par_chunks_mut(chunk)
            .zip(out.spans.par_chunks_mut(ROWS_PER_TASK))
            .enumerate()
            .with_max_len(1)
            .map(|(task, (color, spans))| {
                let _timing = profiler.task(Stage::Shading);
                // Prepared triangles are kept per worker thread: a triangle spans
                // several rows, and often several tasks.
                cache.with_slots(|prepared| {
                    let first = task * chunk;
                    let (mut count, mut samples) = (0, 0);
                    let ids = &vis.triangle[first..first + color.len()];
                    let barys = &vis.barycentrics[first..first + color.len()];
                    let scene = ctx.phong_scene();
                    let row_pixels = lanes::RowPixels {
                        scene: &scene,
                        ids,
                        bary: barys,
                        clear,
                    };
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
                            if row_blocks && end - k >= lanes::ROW_BLOCK {
                                // Eight or sixteen pixels at a time while the row shows
                                // plain Phong triangles; what stops the blocks is lit below,
                                // one run.
                                let mut triangles = PreparedRow {
                                    ctx: &ctx,
                                    prepared: &mut *prepared,
                                };
                                let (stop, lit) = lanes::shade_row(
                                    &row_pixels,
                                    (k, end),
                                    &mut triangles,
                                    &mut out,
                                );
                                count += lit;
                                k = stop;
                                if k == end {
                                    break;
                                }
                            }
                            let id = ids[k];
                            if id == NO_TRIANGLE {
                                // A gap between surfaces: the clear color (or the background),
                                // run by run.
                                let run = k + lanes::run_length(&ids[k..end], id);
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
                            let run = k + lanes::run_length(&ids[k..end], id);
                            // Preparing a triangle starts by reading its source record, which a
                            // frame of a million small triangles finds in memory, not in the
                            // caches, for nearly every triangle: asked for a few pixels ahead.
                            if let Some(&ahead) = ids.get(run + SOURCE_AHEAD) {
                                ctx.prefetch_source(ahead);
                            }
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
                    // Under multisampling, these rows' edge pixels, while their colors and
                    // triangles are at hand.
                    let rows = first / width..(first + out.color.len()) / width;
                    let (shaded, reads) = edges::shade_edges_in_rows(
                        &ctx,
                        &scene,
                        prepared,
                        &vis.samples,
                        rows.start as u32..rows.end as u32,
                        out.color,
                        first,
                        clear,
                    );
                    (count + shaded, samples + reads)
                })
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    stats.pixels_shaded += count;
    stats.texture_samples += samples;
}

/// A worker's prepared triangles as the row blocks ask for them.
struct PreparedRow<'c, 'a, 's, 'f> {
    ctx: &'c ShadeContext<'a>,
    prepared: &'s mut FrameSlots<'f>,
}

impl lanes::RowTriangles for PreparedRow<'_, '_, '_, '_> {
    #[inline(always)]
    fn phong(&mut self, id: u32) -> Option<lanes::PhongView<'_>> {
        let ctx = self.ctx;
        self.prepared
            .get(id, |slot| ctx.prepare(id, slot))
            .phong_view()
    }

    #[inline(always)]
    fn prefetch(&self, id: u32) {
        self.ctx.prefetch_source(id);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_triangles_are_reused_within_a_frame_only() {
        let mut worker = WorkerSlots::default();
        let mut prepared = Vec::new();
        let get = |slots: &mut FrameSlots<'_>, id: u32, prepared: &mut Vec<u32>| {
            let t = slots.get(id, |slot| {
                prepared.push(id);
                slot.id = id;
            });
            assert_eq!(t.id, id);
        };
        let (a, b) = (5, 6);
        {
            let mut slots = worker.for_frame(1, PREPARED_SLOTS);
            for id in [a, b, a, b, a] {
                get(&mut slots, id, &mut prepared);
            }
            assert_eq!(prepared, [a, b]);
            // An id sharing a's slot replaces it.
            for id in [a + PREPARED_SLOTS as u32, a] {
                get(&mut slots, id, &mut prepared);
            }
            assert_eq!(prepared, [a, b, a + PREPARED_SLOTS as u32, a]);
        }
        // Ids are per frame: the next frame prepares every triangle again.
        let mut slots = worker.for_frame(2, PREPARED_SLOTS);
        get(&mut slots, b, &mut prepared);
        assert_eq!(prepared, [a, b, a + PREPARED_SLOTS as u32, a, b]);
    }

    #[test]
    fn multisampled_frames_keep_more_prepared_triangles() {
        // The ids prepared when a frame of `count` slots looks up `ids`.
        fn frame(worker: &mut WorkerSlots, frame: u64, count: usize, ids: &[u32]) -> Vec<u32> {
            let mut prepared = Vec::new();
            let mut slots = worker.for_frame(frame, count);
            for &id in ids {
                let t = slots.get(id, |slot| {
                    prepared.push(id);
                    slot.id = id;
                });
                assert_eq!(t.id, id);
            }
            prepared
        }
        let mut worker = WorkerSlots::default();
        let (one, many) = (PREPARED_SLOTS as u32, PREPARED_SLOTS_MULTISAMPLED as u32);
        // With the multisampled count, ids one sample's slots would share stay apart...
        let ids = [7, 7 + one, 7, 7 + one];
        let prepared = frame(&mut worker, 1, PREPARED_SLOTS_MULTISAMPLED, &ids);
        assert_eq!(prepared, [7, 7 + one]);
        // ...until they are that count apart.
        let prepared = frame(
            &mut worker,
            2,
            PREPARED_SLOTS_MULTISAMPLED,
            &[7, 7 + many, 7],
        );
        assert_eq!(prepared, [7, 7 + many, 7]);
        // Back to one sample: the fewer slots again.
        let prepared = frame(&mut worker, 3, PREPARED_SLOTS, &[7, 7 + one, 7]);
        assert_eq!(prepared, [7, 7 + one, 7]);
        assert_eq!(worker.slots.len(), PREPARED_SLOTS);
    }
}
