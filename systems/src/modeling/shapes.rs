//! Mesh generators: the solids every scene starts from. All are counter-clockwise seen from
//! outside, with unit normals and texture coordinates (u right, v down).

use glam::{Vec2, Vec3};
use limner_engine::Mesh;
use limner_engine::error::{LimnerError, Result};
use limner_engine::geometry;
use std::f32::consts::{PI, TAU};

fn positive(name: &'static str, value: f32) -> Result<f32> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(LimnerError::InvalidParameter {
            name,
            value: value.to_string(),
            expected: "finite and > 0",
        })
    }
}

fn count(name: &'static str, value: u32, min: u32) -> Result<u32> {
    // The upper bound keeps vertex counts far below u32::MAX.
    if (min..=4096).contains(&value) {
        Ok(value)
    } else {
        Err(LimnerError::InvalidParameter {
            name,
            value: value.to_string(),
            expected: "a count in the documented range (at most 4096)",
        })
    }
}

/// Vertex and index arrays being filled by a generator.
#[derive(Default)]
struct Builder {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<u32>,
}

impl Builder {
    /// Appends a vertex and returns its index.
    fn vertex(&mut self, position: Vec3, normal: Vec3, uv: Vec2) -> u32 {
        self.positions.push(position);
        self.normals.push(normal);
        self.uvs.push(uv);
        self.positions.len() as u32 - 1
    }

    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// Appends a disc of `radius` at height `y` facing +Y (`up`) or −Y: a center and a ring.
    fn disc(&mut self, radius: f32, y: f32, segments: u32, up: bool) {
        let n = if up { Vec3::Y } else { Vec3::NEG_Y };
        let center = self.vertex(Vec3::new(0.0, y, 0.0), n, Vec2::splat(0.5));
        for j in 0..segments {
            let (s, c) = (TAU * j as f32 / segments as f32).sin_cos();
            let uv = Vec2::new(0.5 + 0.5 * s, 0.5 - 0.5 * c);
            self.vertex(Vec3::new(radius * s, y, radius * c), n, uv);
        }
        for j in 0..segments {
            let (p, q) = (center + 1 + j, center + 1 + (j + 1) % segments);
            // The ring runs counter-clockwise seen from +Y.
            if up {
                self.triangle(center, p, q);
            } else {
                self.triangle(center, q, p);
            }
        }
    }

    /// Joins a `rows × (cols + 1)`-vertex grid starting at vertex `first` into quads of two
    /// triangles, row `i` above row `i + 1`, columns counter-clockwise seen from outside.
    fn grid(
        &mut self,
        first: u32,
        rows: u32,
        cols: u32,
        skip_first_row_left: bool,
        skip_last_row_right: bool,
    ) {
        let row = cols + 1;
        for i in 0..rows - 1 {
            for j in 0..cols {
                let (a, b) = (first + i * row + j, first + (i + 1) * row + j);
                let (c, d) = (b + 1, a + 1);
                if !(skip_first_row_left && i == 0) {
                    self.triangle(a, b, d);
                }
                if !(skip_last_row_right && i == rows - 2) {
                    self.triangle(d, b, c);
                }
            }
        }
    }

    fn build(self) -> Result<Mesh> {
        Mesh::new(self.positions, self.indices)?
            .with_normals(self.normals)?
            .with_uvs(self.uvs)
    }
}

/// An axis-aligned cube of edge `size` centered at the origin: 24 vertices (4 per face, so
/// each face has its own normal and a full `[0, 1]²` of texture, upright seen from outside).
pub fn cube(size: f32) -> Result<Mesh> {
    let h = positive("size", size)? * 0.5;
    // (outward normal, the face's "up" on its texture); right = up × normal.
    let faces: [(Vec3, Vec3); 6] = [
        (Vec3::X, Vec3::Y),
        (Vec3::NEG_X, Vec3::Y),
        (Vec3::Y, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::Z),
        (Vec3::Z, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y),
    ];
    let mut m = Builder::default();
    for (n, up) in faces {
        let right = up.cross(n);
        // Corners in texture order: top-left, bottom-left, bottom-right, top-right.
        let corners = [
            (-1.0, 1.0, Vec2::new(0.0, 0.0)),
            (-1.0, -1.0, Vec2::new(0.0, 1.0)),
            (1.0, -1.0, Vec2::new(1.0, 1.0)),
            (1.0, 1.0, Vec2::new(1.0, 0.0)),
        ]
        .map(|(s, t, uv)| m.vertex((n + right * s + up * t) * h, n, uv));
        m.triangle(corners[0], corners[1], corners[2]);
        m.triangle(corners[0], corners[2], corners[3]);
    }
    m.build()
}

/// A UV sphere: a `(stacks + 1) × (sectors + 1)` latitude/longitude grid (the seam
/// duplicated), pole rows collapsed into fans, so it has `2 · sectors · (stacks − 1)`
/// triangles. `sectors >= 3`, `stacks >= 2`.
pub fn uv_sphere(radius: f32, sectors: u32, stacks: u32) -> Result<Mesh> {
    let r = positive("radius", radius)?;
    let sectors = count("sectors", sectors, 3)?;
    let stacks = count("stacks", stacks, 2)?;
    let mut m = Builder::default();
    for i in 0..=stacks {
        let v = i as f32 / stacks as f32;
        let (sp, cp) = (v * PI).sin_cos(); // polar angle, 0 at +Y
        for j in 0..=sectors {
            let u = j as f32 / sectors as f32;
            // Longitude runs counter-clockwise seen from +Y: from +Z towards +X.
            let (sa, ca) = (u * TAU).sin_cos();
            let n = Vec3::new(sp * sa, cp, sp * ca);
            m.vertex(n * r, n, Vec2::new(u, v));
        }
    }
    m.grid(0, stacks + 1, sectors, true, true);
    m.build()
}

/// A flat `width × depth` rectangle in the XZ plane facing +Y, centered at the origin.
/// Seen from above with −Z up, `(u, v) = (0, 0)` is its top-left corner.
pub fn plane(width: f32, depth: f32) -> Result<Mesh> {
    let (hw, hd) = (
        positive("width", width)? * 0.5,
        positive("depth", depth)? * 0.5,
    );
    let mut m = Builder::default();
    for (x, z, uv) in [
        (-hw, -hd, Vec2::new(0.0, 0.0)),
        (-hw, hd, Vec2::new(0.0, 1.0)),
        (hw, hd, Vec2::new(1.0, 1.0)),
        (hw, -hd, Vec2::new(1.0, 0.0)),
    ] {
        m.vertex(Vec3::new(x, 0.0, z), Vec3::Y, uv);
    }
    m.triangle(0, 1, 2);
    m.triangle(0, 2, 3);
    m.build()
}

/// A closed cylinder along Y, centered at the origin. `segments >= 3`.
pub fn cylinder(radius: f32, height: f32, segments: u32) -> Result<Mesh> {
    let r = positive("radius", radius)?;
    let h = positive("height", height)? * 0.5;
    let segments = count("segments", segments, 3)?;
    let mut m = Builder::default();
    for (y, v) in [(h, 0.0), (-h, 1.0)] {
        for j in 0..=segments {
            let u = j as f32 / segments as f32;
            let (s, c) = (u * TAU).sin_cos();
            m.vertex(
                Vec3::new(r * s, y, r * c),
                Vec3::new(s, 0.0, c),
                Vec2::new(u, v),
            );
        }
    }
    m.grid(0, 2, segments, false, false);
    m.disc(r, h, segments, true);
    m.disc(r, -h, segments, false);
    m.build()
}

/// A closed cone along Y, apex at `+height/2`, base at `−height/2`. `segments >= 3`.
pub fn cone(radius: f32, height: f32, segments: u32) -> Result<Mesh> {
    let r = positive("radius", radius)?;
    let full = positive("height", height)?;
    let h = full * 0.5;
    let segments = count("segments", segments, 3)?;
    let mut m = Builder::default();
    // Side normals are perpendicular to the slant line: tilted up by atan(r / height).
    let (ny, nr) = (r / full.hypot(r), full / full.hypot(r));
    let slant = |u: f32| {
        let (s, c) = (u * TAU).sin_cos();
        (Vec3::new(r * s, -h, r * c), Vec3::new(nr * s, ny, nr * c))
    };
    for j in 0..segments {
        let (u0, u1) = (j as f32 / segments as f32, (j + 1) as f32 / segments as f32);
        let um = 0.5 * (u0 + u1);
        // One apex vertex per segment, with the normal of the middle of its slant.
        let apex = m.vertex(Vec3::new(0.0, h, 0.0), slant(um).1, Vec2::new(um, 0.0));
        let (p0, n0) = slant(u0);
        let (p1, n1) = slant(u1);
        let b0 = m.vertex(p0, n0, Vec2::new(u0, 1.0));
        let b1 = m.vertex(p1, n1, Vec2::new(u1, 1.0));
        m.triangle(apex, b0, b1);
    }
    m.disc(r, -h, segments, false);
    m.build()
}

/// A torus around Y: tube of radius `minor` whose center circle has radius `major`.
/// `major_segments, minor_segments >= 3`, `minor < major`.
pub fn torus(major: f32, minor: f32, major_segments: u32, minor_segments: u32) -> Result<Mesh> {
    let big = positive("major", major)?;
    let small = positive("minor", minor)?;
    if small >= big {
        return Err(LimnerError::InvalidParameter {
            name: "minor",
            value: small.to_string(),
            expected: "smaller than major",
        });
    }
    let ms = count("major_segments", major_segments, 3)?;
    let ns = count("minor_segments", minor_segments, 3)?;
    let mut m = Builder::default();
    // Rows run around the tube (v), columns around the center circle (u).
    for j in 0..=ns {
        let v = j as f32 / ns as f32;
        let (sv, cv) = (v * TAU).sin_cos();
        for i in 0..=ms {
            let u = i as f32 / ms as f32;
            let (s, c) = (u * TAU).sin_cos();
            let radial = Vec3::new(s, 0.0, c);
            let n = radial * cv - Vec3::Y * sv;
            m.vertex(radial * big + n * small, n, Vec2::new(u, v));
        }
    }
    m.grid(0, ns + 1, ms, false, false);
    m.build()
}

/// The regular n-gon of the book's Example 2.1 as a flat mesh in the XY plane facing +Z:
/// a fan from the center to `n` vertices on a circle of `radius`, the first on +X.
pub fn regular_polygon(n: u32, radius: f32) -> Result<Mesh> {
    let n = count("n", n, 3)?;
    let r = positive("radius", radius)?;
    let ring = geometry::regular_polygon(n as usize, r, Vec2::ZERO, 0.0).ok_or(
        LimnerError::InvalidParameter {
            name: "n",
            value: n.to_string(),
            expected: ">= 3",
        },
    )?;
    let mut m = Builder::default();
    m.vertex(Vec3::ZERO, Vec3::Z, Vec2::splat(0.5));
    for p in &ring {
        m.vertex(
            p.extend(0.0),
            Vec3::Z,
            Vec2::new(0.5 + 0.5 * p.x / r, 0.5 - 0.5 * p.y / r),
        );
    }
    for k in 0..n {
        m.triangle(0, 1 + k, 1 + (k + 1) % n);
    }
    m.build()
}

/// The Utah teapot (Newell's 32 bicubic Bézier patches), each patch a `resolution ×
/// resolution` grid of quads, two triangles each, those collapsed at the lid's and the
/// bottom's poles dropped; normals from the patch derivatives. See [`super::teapot`].
pub fn teapot(resolution: u32) -> Result<Mesh> {
    super::teapot::teapot(resolution)
}
