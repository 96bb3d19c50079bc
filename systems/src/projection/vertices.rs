//! Projection's vertex pass: each vertex of a draw is transformed once per frame, to world
//! space (position and unit normal, for Shading) and to clip space (for clipping), and the
//! vertices inside every clip plane get their outcode and screen position, which all the
//! triangles sharing them reuse.
//!
//! Four vertices go through at a time in structure-of-arrays form on SIMD lanes
//! (`wide::f32x4`). Each lane performs glam's scalar operations in the same order (no fused
//! multiply-add), so the results are bit-identical to [`transform_vertex`], which takes the
//! remainder and is the reference the test holds the lanes to.

use super::{ScreenMap, ScreenVertex, clip_planes, outcode, round_to_i32};
use glam::{Affine3A, Mat3A, Mat4, Vec3, Vec4};
use limner_engine::pipeline::SUBPIXEL_ONE;
use wide::{CmpGe, CmpGt, CmpLe, CmpLt, f32x4, i32x4};

/// Vertices transformed together.
const LANES: usize = 4;

/// What the vertex pass produces for one vertex: world position, world unit normal, clip
/// position, and for a vertex inside every clip plane its outcode and screen position.
pub(super) type Transformed = (Vec3, Vec3, Vec4, Option<(u8, ScreenVertex)>);

/// The transforms of one draw in one view.
pub(super) struct VertexTransform<'a> {
    /// Model to world.
    pub world: &'a Affine3A,
    /// World normals: the inverse transpose of the world matrix.
    pub normal_matrix: &'a Mat3A,
    /// World to clip.
    pub view_projection: &'a Mat4,
    /// Clip to screen.
    pub screen: ScreenMap,
    /// The guard band as multiples of `w` in x and y.
    pub guard: (f32, f32),
}

impl VertexTransform<'_> {
    /// Whether clip-space `p` is inside the near, far and guard-band planes (the planes
    /// triangles are clipped against; the lanes compute the same distances).
    #[inline]
    fn inside(&self, p: Vec4) -> bool {
        p.is_finite()
            && clip_planes(self.guard)
                .iter()
                .all(|plane| plane.distance(p) >= 0.0)
    }

    /// One vertex, with glam's scalar operations.
    #[inline]
    pub(super) fn transform_vertex(&self, p: Vec3, n: Vec3) -> Transformed {
        let world = self.world.transform_point3(p);
        let normal = (*self.normal_matrix * n).normalize_or_zero();
        let clip = *self.view_projection * world.extend(1.0);
        let screen = self
            .inside(clip)
            .then(|| (outcode(clip), self.screen.to_screen(clip)));
        (world, normal, clip, screen)
    }

    /// Transforms `positions` and `normals` into the output slices (as long as they) and
    /// appends each vertex's clip position and screen entry to `clip` and `screen`.
    /// Triangles index `clip` and `screen` by vertex.
    pub(super) fn transform_all(
        &self,
        (positions, normals): (&[Vec3], &[Vec3]),
        (world_positions, world_normals): (&mut [Vec3], &mut [Vec3]),
        clip: &mut Vec<Vec4>,
        screen: &mut Vec<Option<(u8, ScreenVertex)>>,
    ) {
        // A mesh has as many normals as positions, and the output slices are cut to match;
        // the shortest length is taken anyway, so that a mismatch cannot index out of bounds.
        let count = positions
            .len()
            .min(normals.len())
            .min(world_positions.len())
            .min(world_normals.len());
        let whole = count / LANES * LANES;
        for at in (0..whole).step_by(LANES) {
            let out = self.transform_lanes(&positions[at..at + LANES], &normals[at..at + LANES]);
            for (k, (world, normal, c, s)) in out.into_iter().enumerate() {
                world_positions[at + k] = world;
                world_normals[at + k] = normal;
                clip.push(c);
                screen.push(s);
            }
        }
        for at in whole..count {
            let (world, normal, c, s) = self.transform_vertex(positions[at], normals[at]);
            world_positions[at] = world;
            world_normals[at] = normal;
            clip.push(c);
            screen.push(s);
        }
    }

    /// [`Self::transform_vertex`] for four vertices on SIMD lanes.
    #[inline]
    fn transform_lanes(&self, positions: &[Vec3], normals: &[Vec3]) -> [Transformed; LANES] {
        // Plain code rather than `array::map`: its closures are not inlined here.
        let lanes = |v: &[Vec3]| {
            (
                f32x4::from([v[0].x, v[1].x, v[2].x, v[3].x]),
                f32x4::from([v[0].y, v[1].y, v[2].y, v[3].y]),
                f32x4::from([v[0].z, v[1].z, v[2].z, v[3].z]),
            )
        };
        let s = f32x4::splat;
        // Affine3A::transform_point3: ((x_axis·x + y_axis·y) + z_axis·z) + translation.
        let (px, py, pz) = lanes(positions);
        let (m, t) = (&self.world.matrix3, self.world.translation);
        let row =
            |c: usize| s(m.x_axis[c]) * px + s(m.y_axis[c]) * py + s(m.z_axis[c]) * pz + s(t[c]);
        let world = [row(0), row(1), row(2)];
        // Mat3A · Vec3 ((x_axis·x + y_axis·y) + z_axis·z), then normalize_or_zero.
        let (nx, ny, nz) = lanes(normals);
        let nm = self.normal_matrix;
        let row = |c: usize| s(nm.x_axis[c]) * nx + s(nm.y_axis[c]) * ny + s(nm.z_axis[c]) * nz;
        let normal = [row(0), row(1), row(2)];
        let length = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
        let rcp = f32x4::ONE / length;
        let unit = rcp.is_finite() & rcp.cmp_gt(f32x4::ZERO);
        let normal = [
            unit.blend(normal[0] * rcp, f32x4::ZERO),
            unit.blend(normal[1] * rcp, f32x4::ZERO),
            unit.blend(normal[2] * rcp, f32x4::ZERO),
        ];
        // Mat4 · (world, 1): ((x_axis·x + y_axis·y) + z_axis·z) + w_axis·1.
        let vp = self.view_projection;
        let row = |c: usize| {
            s(vp.x_axis[c]) * world[0]
                + s(vp.y_axis[c]) * world[1]
                + s(vp.z_axis[c]) * world[2]
                + s(vp.w_axis[c])
        };
        let clip = [row(0), row(1), row(2), row(3)];
        let [x, y, z, w] = clip;
        // The masks of `inside` and `outcode`, one bit per lane.
        let (gx, gy) = (s(self.guard.0), s(self.guard.1));
        let zero = f32x4::ZERO;
        let finite = x.is_finite() & y.is_finite() & z.is_finite() & w.is_finite();
        let inside = (finite
            & z.cmp_ge(zero)
            & (w - z).cmp_ge(zero)
            & (x + gx * w).cmp_ge(zero)
            & (gx * w - x).cmp_ge(zero)
            & (y + gy * w).cmp_ge(zero)
            & (gy * w - y).cmp_ge(zero))
        .move_mask();
        let codes = [
            x.cmp_lt(-w),
            x.cmp_gt(w),
            y.cmp_lt(-w),
            y.cmp_gt(w),
            z.cmp_lt(zero),
            z.cmp_gt(w),
        ];
        // to_screen: the divide, the viewport, and 24.8 fixed point.
        let vp = &self.screen;
        let inv_w = f32x4::ONE / w;
        let (nx, ny, nz) = (x * inv_w, y * inv_w, z * inv_w);
        let one = f32x4::ONE;
        let half = s(0.5);
        let sub = s(SUBPIXEL_ONE as f32);
        let sx = (s(vp.x) + (nx + one) * half * s(vp.width)) * sub;
        let sy = (s(vp.y) + (one - ny) * half * s(vp.height)) * sub;
        // Rounded on the lanes where that is exact; the others (far outside any guard band,
        // or NaN) go through the scalar rounding.
        let limit = s(EXACT_ROUNDING);
        let exact = (sx.abs().cmp_lt(limit) & sy.abs().cmp_lt(limit)).move_mask();
        let (fx, fy) = (round_lanes(sx).to_array(), round_lanes(sy).to_array());
        let bit = |m: f32x4, value: f32| m.blend(s(value), zero);
        let code = (bit(codes[0], 1.0)
            + bit(codes[1], 2.0)
            + bit(codes[2], 4.0)
            + bit(codes[3], 8.0)
            + bit(codes[4], 16.0)
            + bit(codes[5], 32.0))
        .fast_trunc_int()
        .to_array();
        let (sx, sy, nz, inv_w) = (
            sx.to_array(),
            sy.to_array(),
            nz.to_array(),
            inv_w.to_array(),
        );
        let [wx, wy, wz] = [
            world[0].to_array(),
            world[1].to_array(),
            world[2].to_array(),
        ];
        let [ux, uy, uz] = [
            normal[0].to_array(),
            normal[1].to_array(),
            normal[2].to_array(),
        ];
        let [cx, cy, cz, cw] = [x.to_array(), y.to_array(), z.to_array(), w.to_array()];
        let mut out = [(Vec3::ZERO, Vec3::ZERO, Vec4::ZERO, None); LANES];
        for (k, out) in out.iter_mut().enumerate() {
            let screen = (inside >> k & 1 == 1).then(|| {
                let fixed = if exact >> k & 1 == 1 {
                    [fx[k], fy[k]]
                } else {
                    [round_to_i32(sx[k]), round_to_i32(sy[k])]
                };
                (code[k] as u8, (fixed, nz[k].clamp(0.0, 1.0), inv_w[k]))
            });
            *out = (
                Vec3::new(wx[k], wy[k], wz[k]),
                Vec3::new(ux[k], uy[k], uz[k]),
                Vec4::new(cx[k], cy[k], cz[k], cw[k]),
                screen,
            );
        }
        out
    }
}

/// Below this magnitude [`round_lanes`] equals [`round_to_i32`] (no saturation).
const EXACT_ROUNDING: f32 = (1u32 << 30) as f32;

/// [`round_to_i32`] per lane, for magnitudes below [`EXACT_ROUNDING`]: truncation toward
/// zero, then one step away from zero where the dropped fraction is at least one half.
/// Below 2²³ the fraction and the sum are exact; above it every `f32` is whole.
#[inline(always)]
fn round_lanes(v: f32x4) -> i32x4 {
    let whole = v.fast_trunc_int().round_float();
    let fraction = v - whole;
    let (zero, one) = (f32x4::ZERO, f32x4::ONE);
    let up = fraction.cmp_ge(f32x4::splat(0.5)).blend(one, zero);
    let down = fraction.cmp_le(f32x4::splat(-0.5)).blend(one, zero);
    (whole + up - down).fast_trunc_int()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::Rng;
    use glam::Quat;
    use limner_engine::camera::Viewport;

    #[test]
    fn lanes_are_bit_identical_to_the_scalar_vertex() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let viewport = Viewport {
            x: 3,
            y: 5,
            width: 640,
            height: 360,
        };
        let guard = (
            1.0 + 2.0 * 8192.0 / viewport.width as f32,
            1.0 + 2.0 * 8192.0 / viewport.height as f32,
        );
        let projection =
            glam::camera::rh::proj::directx::perspective(0.9, 640.0 / 360.0, 0.1, 100.0);
        for case in 0..200 {
            // Scaled (sometimes mirrored or flattened), rotated, moved models.
            let mut scale = Vec3::new(
                rng.range(0.2, 3.0),
                rng.range(0.2, 3.0),
                rng.range(0.2, 3.0),
            );
            if case % 5 == 0 {
                scale.x = -scale.x;
            }
            if case % 17 == 0 {
                scale.z = 0.0; // a singular matrix: non-finite normals
            }
            let rotation = Quat::from_axis_angle(rng.vec3(1.0).normalize(), rng.range(0.0, 6.0));
            let world = Affine3A::from_scale_rotation_translation(scale, rotation, rng.vec3(3.0));
            let normal_matrix = world.matrix3.inverse().transpose();
            let eye = rng.vec3(8.0);
            let view = glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y);
            let view_projection = projection * view;
            let transform = VertexTransform {
                world: &world,
                normal_matrix: &normal_matrix,
                view_projection: &view_projection,
                screen: ScreenMap::of(&viewport),
                guard,
            };
            // Vertices in front, behind, at and beyond the guard band; zero normals; the
            // eye itself (w = 0); a count that leaves a remainder.
            let count = 4 * 6 + case % 4;
            let mut positions: Vec<Vec3> = (0..count)
                .map(|_| rng.vec3([2.0, 20.0, 2000.0][case % 3]))
                .collect();
            let mut normals: Vec<Vec3> = (0..count).map(|_| rng.vec3(1.0)).collect();
            normals[1] = Vec3::ZERO;
            if let Some(inverse) = Some(world.inverse()).filter(|_| case % 17 != 0) {
                positions[2] = inverse.transform_point3(eye);
            }
            if case % 7 == 0 {
                positions[3] = Vec3::new(f32::NAN, 0.0, 1.0);
                positions[5] = Vec3::new(f32::INFINITY, 0.0, 1.0);
            }
            let (mut world_positions, mut world_normals) =
                (vec![Vec3::NAN; count], vec![Vec3::NAN; count]);
            let (mut clip, mut screen) = (Vec::new(), Vec::new());
            transform.transform_all(
                (&positions, &normals),
                (&mut world_positions, &mut world_normals),
                &mut clip,
                &mut screen,
            );
            let bits3 = |v: Vec3| v.to_array().map(f32::to_bits);
            let mut inside = 0;
            for k in 0..count {
                let (w, n, c, s) = transform.transform_vertex(positions[k], normals[k]);
                assert_eq!(
                    bits3(world_positions[k]),
                    bits3(w),
                    "case {case} vertex {k}"
                );
                assert_eq!(bits3(world_normals[k]), bits3(n), "case {case} vertex {k}");
                assert_eq!(
                    clip[k].to_array().map(f32::to_bits),
                    c.to_array().map(f32::to_bits),
                    "case {case} vertex {k}"
                );
                let screen_bits = |s: Option<(u8, ScreenVertex)>| {
                    s.map(|(code, (xy, z, inv_w))| (code, xy, z.to_bits(), inv_w.to_bits()))
                };
                assert_eq!(
                    screen_bits(screen[k]),
                    screen_bits(s),
                    "case {case} vertex {k}"
                );
                inside += usize::from(s.is_some());
            }
            assert!(inside > 0 || case % 3 == 2, "case {case}: no vertex inside");
        }
    }
}
