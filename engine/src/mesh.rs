//! Triangle meshes: flat per-vertex arrays plus a `u32` triangle list, validated on creation
//! so that no stage ever meets NaN positions or out-of-range indices.

use crate::assets::Handle;
use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3, Vec4};

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box's center.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the box's size along each axis.
    pub fn half_extents(&self) -> Vec3 {
        (self.max - self.min) * 0.5
    }
}

/// A bounding sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    /// Center.
    pub center: Vec3,
    /// Radius (0 for a point).
    pub radius: f32,
}

/// What the index list draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Topology {
    /// Filled triangles.
    #[default]
    Triangles,
    /// One-pixel-wide line segments (each "triangle" `[a, b, b]` is the segment `a`–`b`).
    Lines,
    /// One-pixel points (each "triangle" `[a, a, a]` is the point `a`).
    Points,
}

/// Per-vertex skinning data: up to four joints (indices into the entity's
/// [`crate::animation::Skin`]) and their weights.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinWeights {
    /// Joint indices per vertex.
    pub joints: Vec<[u16; 4]>,
    /// Weights per vertex (summing to 1).
    pub weights: Vec<Vec4>,
}

/// A mesh: positions, normals, texture coordinates (up to two sets), optional vertex colors,
/// tangents and skin weights, and a counter-clockwise triangle list (lines and points are
/// stored as degenerate triangles, see [`Topology`]). Fields are private so that every mesh
/// stays valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    uvs1: Option<Vec<Vec2>>,
    colors: Option<Vec<Vec4>>,
    tangents: Option<Vec<Vec4>>,
    skin: Option<SkinWeights>,
    indices: Vec<u32>,
    topology: Topology,
    bounds: Option<Aabb>,
    line_width: f32,
}

fn check_finite<const N: usize>(
    attribute: &'static str,
    values: impl Iterator<Item = [f32; N]>,
) -> Result<()> {
    for (index, v) in values.enumerate() {
        if v.iter().any(|c| !c.is_finite()) {
            return Err(LimnerError::NonFiniteVertex {
                attribute,
                index,
                value: format!("{v:?}"),
            });
        }
    }
    Ok(())
}

fn check_len(attribute: &'static str, len: usize, vertex_count: usize) -> Result<()> {
    if len != vertex_count {
        return Err(LimnerError::AttributeLength {
            attribute,
            len,
            vertex_count,
        });
    }
    Ok(())
}

impl Mesh {
    /// A mesh from positions and a triangle list. Normals are computed from the faces
    /// (area-weighted, so shared vertices get smooth normals); uvs start at zero.
    pub fn new(positions: Vec<Vec3>, indices: Vec<u32>) -> Result<Self> {
        check_finite("positions", positions.iter().map(|p| p.to_array()))?;
        if !indices.len().is_multiple_of(3) {
            return Err(LimnerError::IndicesNotTriangles { len: indices.len() });
        }
        let vertex_count = positions.len();
        for (position, &value) in indices.iter().enumerate() {
            if value as usize >= vertex_count {
                return Err(LimnerError::IndexOutOfRange {
                    position,
                    value,
                    vertex_count,
                });
            }
        }
        let bounds = aabb_of(&positions);
        let mut mesh = Self {
            normals: Vec::new(),
            uvs: vec![Vec2::ZERO; vertex_count],
            uvs1: None,
            colors: None,
            tangents: None,
            skin: None,
            positions,
            indices,
            topology: Topology::Triangles,
            bounds,
            line_width: 1.0,
        };
        mesh.normals = mesh.face_normals_per_vertex();
        Ok(mesh)
    }

    /// Line segments between pairs of `indices` (so `indices.len()` must be even).
    pub fn lines(positions: Vec<Vec3>, indices: &[u32]) -> Result<Self> {
        if !indices.len().is_multiple_of(2) {
            return Err(LimnerError::IndicesNotLines { len: indices.len() });
        }
        let triples = indices
            .chunks_exact(2)
            .flat_map(|s| [s[0], s[1], s[1]])
            .collect();
        let mut mesh = Self::new(positions, triples)?;
        mesh.topology = Topology::Lines;
        Ok(mesh)
    }

    /// One point per index.
    pub fn points(positions: Vec<Vec3>, indices: &[u32]) -> Result<Self> {
        let triples = indices.iter().flat_map(|&i| [i, i, i]).collect();
        let mut mesh = Self::new(positions, triples)?;
        mesh.topology = Topology::Points;
        Ok(mesh)
    }

    /// The same surface with every triangle given its own three vertices and its face
    /// normal: flat shading for meshes that come without normals (glTF's rule).
    pub fn unwelded(&self) -> Self {
        let order: Vec<usize> = self.indices.iter().map(|&i| i as usize).collect();
        let gather2 = |v: &[Vec2]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let gather4 = |v: &[Vec4]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let positions: Vec<Vec3> = order.iter().map(|&i| self.positions[i]).collect();
        let normals = positions
            .chunks_exact(3)
            .flat_map(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
                [n; 3]
            })
            .collect();
        Self {
            normals,
            uvs: gather2(&self.uvs),
            uvs1: self.uvs1.as_deref().map(gather2),
            colors: self.colors.as_deref().map(gather4),
            tangents: self.tangents.as_deref().map(gather4),
            skin: self.skin.as_ref().map(|s| SkinWeights {
                joints: order.iter().map(|&i| s.joints[i]).collect(),
                weights: gather4(&s.weights),
            }),
            indices: (0..order.len() as u32).collect(),
            topology: self.topology,
            bounds: self.bounds,
            line_width: self.line_width,
            positions,
        }
    }

    /// Overwrites the positions and normals in place (same length), e.g. with skinned ones;
    /// the buffers are reused, so deforming a mesh every frame allocates nothing.
    pub fn set_deformed(&mut self, positions: &[Vec3], normals: &[Vec3]) -> Result<()> {
        check_len("positions", positions.len(), self.positions.len())?;
        check_len("normals", normals.len(), self.positions.len())?;
        check_finite("positions", positions.iter().map(|p| p.to_array()))?;
        self.positions.copy_from_slice(positions);
        self.normals.copy_from_slice(normals);
        self.bounds = aabb_of(positions);
        Ok(())
    }

    /// Replaces the normals (normalized here; a zero normal stays zero).
    pub fn with_normals(mut self, normals: Vec<Vec3>) -> Result<Self> {
        check_len("normals", normals.len(), self.positions.len())?;
        check_finite("normals", normals.iter().map(|n| n.to_array()))?;
        self.normals = normals.into_iter().map(Vec3::normalize_or_zero).collect();
        Ok(self)
    }

    /// Sets the texture coordinates (u right, v down: `(0, 0)` is the image's top-left texel).
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Result<Self> {
        check_len("uvs", uvs.len(), self.positions.len())?;
        check_finite("uvs", uvs.iter().map(|t| t.to_array()))?;
        self.uvs = uvs;
        Ok(self)
    }

    /// Sets the second texture-coordinate set (`TEXCOORD_1`).
    pub fn with_uvs1(mut self, uvs: Vec<Vec2>) -> Result<Self> {
        check_len("uvs1", uvs.len(), self.positions.len())?;
        check_finite("uvs1", uvs.iter().map(|t| t.to_array()))?;
        self.uvs1 = Some(uvs);
        Ok(self)
    }

    /// Sets tangents: `xyz` along increasing u, `w = ±1` the handedness of the bitangent.
    pub fn with_tangents(mut self, tangents: Vec<Vec4>) -> Result<Self> {
        check_len("tangents", tangents.len(), self.positions.len())?;
        check_finite("tangents", tangents.iter().map(|t| t.to_array()))?;
        self.tangents = Some(tangents);
        Ok(self)
    }

    /// Computes tangents with the MikkTSpace algorithm (what glTF asks for, and what
    /// normal maps are baked against) from the positions, normals and uv set `uv_set`.
    /// Triangles whose uvs are degenerate get a tangent orthogonal to their normal.
    pub fn with_generated_tangents(mut self, uv_set: u32) -> Self {
        struct Faces<'a> {
            mesh: &'a Mesh,
            uvs: &'a [Vec2],
            out: Vec<Vec4>,
        }
        impl Faces<'_> {
            fn vertex(&self, face: usize, vert: usize) -> usize {
                self.mesh.indices[face * 3 + vert] as usize
            }
        }
        impl mikktspace::Geometry for Faces<'_> {
            fn num_faces(&self) -> usize {
                self.mesh.indices.len() / 3
            }
            fn num_vertices_of_face(&self, _face: usize) -> usize {
                3
            }
            fn position(&self, face: usize, vert: usize) -> [f32; 3] {
                self.mesh.positions[self.vertex(face, vert)].to_array()
            }
            fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
                self.mesh.normals[self.vertex(face, vert)].to_array()
            }
            fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
                self.uvs[self.vertex(face, vert)].to_array()
            }
            fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
                let i = self.vertex(face, vert);
                self.out[i] = Vec4::from(tangent);
            }
        }
        let fallback = self
            .normals
            .iter()
            .map(|n| n.any_orthonormal_vector().extend(1.0))
            .collect();
        let mut faces = Faces {
            mesh: &self,
            uvs: self.uv_set(uv_set),
            out: fallback,
        };
        mikktspace::generate_tangents(&mut faces);
        let tangents = faces
            .out
            .into_iter()
            .map(|t| if t.is_finite() { t } else { Vec4::X })
            .collect();
        self.tangents = Some(tangents);
        self
    }

    /// Sets per-vertex joints and weights for skinning.
    pub fn with_skin_weights(mut self, joints: Vec<[u16; 4]>, weights: Vec<Vec4>) -> Result<Self> {
        check_len("joints", joints.len(), self.positions.len())?;
        check_len("weights", weights.len(), self.positions.len())?;
        check_finite("weights", weights.iter().map(|w| w.to_array()))?;
        self.skin = Some(SkinWeights { joints, weights });
        Ok(self)
    }

    /// Sets linear RGBA vertex colors (multiplied into the material's base color).
    pub fn with_colors(mut self, colors: Vec<Vec4>) -> Result<Self> {
        check_len("colors", colors.len(), self.positions.len())?;
        check_finite("colors", colors.iter().map(|c| c.to_array()))?;
        self.colors = Some(colors);
        Ok(self)
    }

    /// Sets the width of a line mesh's segments in pixels (finite, in `1..=64`): width 1 is
    /// rasterized with Bresenham's algorithm (one pixel per step of the major axis), wider
    /// lines as screen-space quads of that width (on the GPU backend its vertex shader
    /// expands each segment into the same quad).
    pub fn with_line_width(mut self, width: f32) -> Result<Self> {
        if !(width.is_finite() && (1.0..=64.0).contains(&width)) {
            return Err(LimnerError::InvalidParameter {
                name: "line width",
                value: width.to_string(),
                expected: "finite, in 1..=64 pixels",
            });
        }
        self.line_width = width;
        Ok(self)
    }

    /// The width of line segments in pixels (1 unless set).
    pub fn line_width(&self) -> f32 {
        self.line_width
    }

    /// Vertex positions in model space.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Unit vertex normals in model space.
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// Texture coordinates.
    pub fn uvs(&self) -> &[Vec2] {
        &self.uvs
    }

    /// Texture-coordinate set `set` (0 or 1); a missing set 1 falls back to set 0.
    pub fn uv_set(&self, set: u32) -> &[Vec2] {
        match (set, &self.uvs1) {
            (1, Some(uvs1)) => uvs1,
            _ => &self.uvs,
        }
    }

    /// Tangents (`w` = handedness), if the mesh has them.
    pub fn tangents(&self) -> Option<&[Vec4]> {
        self.tangents.as_deref()
    }

    /// Skinning joints and weights, if any.
    pub fn skin_weights(&self) -> Option<&SkinWeights> {
        self.skin.as_ref()
    }

    /// What the index list draws.
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// Linear RGBA vertex colors, if the mesh has them.
    pub fn colors(&self) -> Option<&[Vec4]> {
        self.colors.as_deref()
    }

    /// The triangle list: three indices per triangle, counter-clockwise seen from the front.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Axis-aligned bounds of the positions (`None` for a mesh without vertices).
    pub fn aabb(&self) -> Option<Aabb> {
        self.bounds
    }

    /// A sphere around the bounding box (`None` for a mesh without vertices).
    pub fn bounding_sphere(&self) -> Option<BoundingSphere> {
        self.bounds.map(|b| BoundingSphere {
            center: b.center(),
            radius: b.half_extents().length(),
        })
    }

    /// Per-vertex normals as the area-weighted sum of the normals of the faces around each
    /// vertex (the cross product's length is twice the face area).
    fn face_normals_per_vertex(&self) -> Vec<Vec3> {
        let mut sum = vec![Vec3::ZERO; self.positions.len()];
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a);
            for &i in tri {
                sum[i as usize] += n;
            }
        }
        sum.into_iter().map(Vec3::normalize_or_zero).collect()
    }
}

/// Axis-aligned bounds of a point set (`None` when empty).
fn aabb_of(positions: &[Vec3]) -> Option<Aabb> {
    positions.split_first().map(|(first, rest)| {
        rest.iter().fold(
            Aabb {
                min: *first,
                max: *first,
            },
            |b, &p| Aabb {
                min: b.min.min(p),
                max: b.max.max(p),
            },
        )
    })
}

/// Points an entity at its [`Mesh`] in `Assets<Mesh>`.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
#[require(crate::Transform, WorldBounds)]
pub struct Mesh3d(pub Handle<Mesh>);

/// The mesh's bounding sphere in world space, written by the Transform stage
/// (`None` for a mesh without vertices).
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct WorldBounds(pub Option<BoundingSphere>);
