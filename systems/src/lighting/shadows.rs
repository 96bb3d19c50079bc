//! Shadow lookups: how much of a shadow-casting light reaches a surface point, from the
//! shadow maps Rasterization rendered. The GPU backend's `shader.wgsl` computes the same
//! (`shadow_visibility` there); keep the two in step.
//!
//! The point is first moved off its surface: along its normal by `normal_bias` texels
//! (the world size of a texel at the point) and towards the light by `depth_bias`, which
//! removes self-shadowing ("acne") where the map's texels straddle the surface. It is then
//! projected into the light's map (the cascade whose depth range holds it, the spot map, or
//! the cube face of its major axis) and compared with the `(2r + 1)²` texels around the one
//! it falls in ("percentage-closer filtering"): a texel passes where the point is not
//! farther than the nearest caster there; texels outside the map pass. The result is the
//! fraction that pass.

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::Vec3;
use limner_engine::ShadowSettings;
use limner_engine::pipeline::{
    LightShadow, LightShadowKind, ShadowMap, ShadowMaps, ShadowView, ShadowViews, View,
};

/// What the stages that light pixels read of the shadows: Visibility's shadow views and
/// Rasterization's maps.
#[derive(SystemParam)]
pub struct ShadowInputs<'w> {
    /// The shadow-casting lights and their views.
    pub views: Res<'w, ShadowViews>,
    /// Their depth maps.
    pub maps: Res<'w, ShadowMaps>,
}

impl ShadowInputs<'_> {
    /// The lookup for points seen by `camera`.
    pub fn lookup(&self, camera: &View) -> ShadowLookup<'_> {
        ShadowLookup::new(&self.views, &self.maps, camera)
    }
}

/// The frame's shadow maps as Shading reads them.
#[derive(Debug, Clone, Copy)]
pub struct ShadowLookup<'a> {
    lights: &'a [LightShadow],
    views: &'a [ShadowView],
    maps: &'a [ShadowMap],
    eye: Vec3,
    forward: Vec3,
}

impl<'a> ShadowLookup<'a> {
    /// No shadows: every light reaches every point.
    pub const NONE: ShadowLookup<'static> = ShadowLookup {
        lights: &[],
        views: &[],
        maps: &[],
        eye: Vec3::ZERO,
        forward: Vec3::NEG_Z,
    };

    /// The frame's shadows, seen from `camera` (whose depth picks the cascades).
    pub fn new(views: &'a ShadowViews, maps: &'a ShadowMaps, camera: &View) -> Self {
        Self {
            lights: &views.lights,
            views: &views.views,
            maps: &maps.maps,
            eye: camera.eye,
            forward: camera.forward,
        }
    }

    /// The fraction of light `shadow` (an index into [`ShadowViews::lights`]) that reaches
    /// point `p` with unit normal `n`, `to_light` being the unit direction towards the light.
    #[inline]
    pub fn visibility(&self, shadow: u32, p: Vec3, n: Vec3, to_light: Vec3) -> f32 {
        let Some(light) = self.lights.get(shadow as usize) else {
            return 1.0;
        };
        let Some(index) = view_of(light, p, self.eye, self.forward) else {
            return 1.0;
        };
        let i = (light.first_view + index) as usize;
        match (self.views.get(i), self.maps.get(i)) {
            (Some(view), Some(map)) if !map.depth.is_empty() => {
                visibility_in(view, map, &light.settings, p, n, to_light)
            }
            _ => 1.0,
        }
    }
}

/// Which of a light's views holds point `p` (`None`: beyond the last cascade).
#[inline]
pub fn view_of(light: &LightShadow, p: Vec3, eye: Vec3, forward: Vec3) -> Option<u32> {
    match light.kind {
        LightShadowKind::Cascades { splits } => {
            let depth = (p - eye).dot(forward);
            (0..light.view_count).find(|&i| depth <= splits[i as usize])
        }
        LightShadowKind::Spot => Some(0),
        LightShadowKind::Cube { position } => Some(cube_face(p - position)),
    }
}

/// The cube face of direction `d`: its major axis, +X, −X, +Y, −Y, +Z, −Z (ties go to the
/// earlier axis).
#[inline]
pub fn cube_face(d: Vec3) -> u32 {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        u32::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + u32::from(d.y < 0.0)
    } else {
        4 + u32::from(d.z < 0.0)
    }
}

/// PCF visibility of point `p` in one view's map.
#[inline]
pub fn visibility_in(
    view: &ShadowView,
    map: &ShadowMap,
    settings: &ShadowSettings,
    p: Vec3,
    n: Vec3,
    to_light: Vec3,
) -> f32 {
    let texel = if view.orthographic {
        view.texel
    } else {
        view.texel * (p - view.origin).dot(view.forward).max(0.0)
    };
    let q = p + n * (settings.normal_bias * texel) + to_light * settings.depth_bias;
    let clip = view.view_projection * q.extend(1.0);
    if clip.w.is_nan() || clip.w <= 0.0 {
        return 1.0; // behind the light
    }
    let ndc = clip.truncate() / clip.w;
    if ndc.z.is_nan() || ndc.z > 1.0 {
        return 1.0; // beyond the map's far plane: nothing there casts
    }
    let size = map.size as f32;
    let (fx, fy) = ((ndc.x + 1.0) * 0.5 * size, (1.0 - ndc.y) * 0.5 * size);
    // Far outside the map (or not finite): no caster there.
    if !(fx.abs() < 1e9 && fy.abs() < 1e9) {
        return 1.0;
    }
    let (tx, ty) = (floor_to_i64(fx), floor_to_i64(fy));
    let r = i64::from(settings.pcf_radius);
    let side = i64::from(map.size);
    let taps = (2 * r + 1) * (2 * r + 1);
    let mut lit = 0u32;
    if tx - r >= 0 && ty - r >= 0 && tx + r < side && ty + r < side {
        // The whole kernel is inside the map: a row slice per kernel row.
        let width = (2 * r + 1) as usize;
        for y in ty - r..=ty + r {
            let start = (y * side + tx - r) as usize;
            let row = &map.depth[start..start + width];
            lit += row.iter().map(|&d| u32::from(ndc.z <= d)).sum::<u32>();
        }
    } else {
        for y in ty - r..=ty + r {
            for x in tx - r..=tx + r {
                let inside = (0..side).contains(&x) && (0..side).contains(&y);
                if !inside || ndc.z <= map.depth[(y * side + x) as usize] {
                    lit += 1;
                }
            }
        }
    }
    lit as f32 / taps as f32
}

/// `v.floor() as i64` for `|v| < 1e9` without libm's `floorf` (a call per lookup on the
/// baseline x86-64 target).
#[inline]
fn floor_to_i64(v: f32) -> i64 {
    let t = v as i64; // toward zero
    t - i64::from(v < t as f32)
}
