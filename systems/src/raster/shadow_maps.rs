//! Rasterization for the shadow views: depth only. Each view's triangles are binned into
//! bands of rows like the camera's, with the same fixed-point edge functions and top-left
//! rule, and every covered texel center keeps the nearest depth ("less"). No triangle ids
//! or barycentrics are stored. Keeping the minimum does not depend on the order the
//! triangles arrive in, and each band is written by one worker, so the maps are the same
//! whatever the thread count.

use super::{BAND_ROWS, Bins, Coverage, PixelRect};
use bevy_ecs::prelude::*;
use limner_engine::pipeline::{RenderStats, ShadowGeometry, ShadowMap, ShadowMaps, ShadowViews};
use limner_engine::{Profiler, Stage, WorkerPool};
use rayon::prelude::*;

/// What the shadow rasterizer keeps between frames.
#[derive(Default)]
pub struct MapScratch {
    bins: Bins,
    /// Maps of views that went away, with their memory, for views that come.
    spare: Vec<ShadowMap>,
}

/// Renders every shadow view's triangles into its [`ShadowMaps`] entry.
pub fn rasterize_shadow_maps(
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    views: Res<ShadowViews>,
    geometry: Res<ShadowGeometry>,
    mut maps: ResMut<ShadowMaps>,
    mut stats: ResMut<RenderStats>,
    mut scratch: Local<MapScratch>,
) {
    let maps = &mut *maps;
    let MapScratch { bins, spare } = &mut *scratch;
    // One map per view; maps of views that went away wait in `spare` with their memory for
    // views that come (casters leaving a cube face, a cascade less: no allocation then).
    let wanted = views.views.len();
    while maps.maps.len() > wanted {
        spare.extend(maps.maps.pop());
    }
    while maps.maps.len() < wanted {
        maps.maps.push(spare.pop().unwrap_or_default());
    }
    let (mut tested, mut passed) = (0, 0);
    for (v, ((view, triangles), map)) in views
        .views
        .iter()
        .zip(&geometry.views)
        .zip(maps.maps.iter_mut())
        .enumerate()
    {
        let size = view.size;
        map.size = size;
        map.depth.clear();
        map.depth.resize(size as usize * size as usize, 1.0);
        let whole = PixelRect {
            x0: 0,
            y0: 0,
            x1: size,
            y1: size,
        };
        let band_len = (BAND_ROWS * size) as usize;
        map.triangles = triangles.len() as u64;
        (map.fragments, map.fragments_passed) = pool.install(|| {
            bins.sort::<false>(triangles, whole, size.div_ceil(BAND_ROWS) as usize);
            let bins = &*bins;
            map.depth
                .par_chunks_mut(band_len)
                .enumerate()
                .map(|(band, depth)| {
                    let _timing = profiler.shadow_task(Stage::Rasterization, v as u32);
                    let y0 = band as u32 * BAND_ROWS;
                    let rect = PixelRect {
                        y0,
                        y1: (y0 + BAND_ROWS).min(size),
                        ..whole
                    };
                    let mut counts = (0u64, 0u64);
                    for index in bins.band(band) {
                        let (t, p) =
                            depth_triangle(&triangles[index as usize], rect, y0, size, depth);
                        counts = (counts.0 + t, counts.1 + p);
                    }
                    counts
                })
                .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
        });
        tested += map.fragments;
        passed += map.fragments_passed;
    }
    stats.shadow_fragments += tested;
    stats.shadow_fragments_passed += passed;
}

/// Writes one triangle's depth into the band of rows starting at `y0`; returns the texels
/// tested and, of those, the ones it was nearer in (written). Each band takes its
/// triangles in submission order, the order a GPU's depth test sees them in, so the second
/// count is what an occlusion query counts for the same draws.
#[inline]
fn depth_triangle(
    tri: &limner_engine::pipeline::ScreenTriangle,
    rect: PixelRect,
    y0: u32,
    width: u32,
    depth: &mut [f32],
) -> (u64, u64) {
    let Some(coverage) = Coverage::new(tri, rect) else {
        return (0, 0);
    };
    let steps = coverage.steps();
    let z = tri.z;
    let (mut tested, mut passed) = (0u64, 0u64);
    coverage.rows(|y, run, mut e| {
        let row = ((y - y0) * width) as usize;
        tested += u64::from(run.end - run.start);
        for x in run {
            let l = coverage.lambda(&e);
            let d = l[0] * z[0] + l[1] * z[1] + l[2] * z[2];
            let texel = &mut depth[row + x as usize];
            let nearer = d < *texel;
            if nearer {
                *texel = d;
            }
            passed += u64::from(nearer);
            for i in 0..3 {
                e[i] += steps[i];
            }
        }
    });
    (tested, passed)
}
