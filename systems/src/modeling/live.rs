//! The shape descriptions as live components: the Modeling stage turns each
//! [`BezierCurve`], [`BSplineCurve`], [`NurbsCurve`], [`RationalBezierCurve`],
//! [`NurbsSurface`], [`Patches`], [`LSystemModel`] and [`Terrain`] into a `Mesh` asset and
//! points the entity's `Mesh3d` at it — only in a frame where the component (or its style)
//! changed, found with bevy's `Changed<>` filters, so a scene without such components, or
//! with still ones, costs nothing but the empty queries. An animated control point thus
//! animates its curve or surface from the next frame on. Every rebuild is counted in
//! `RenderStats::meshes_tessellated`.
//!
//! [`Wireframe`] draws any mesh's edges as a line mesh on a child entity, rebuilt when the
//! mesh asset's version changes.

use super::curves::{BSplineCurve, BezierCurve, Curve, NurbsCurve, RationalBezierCurve};
use super::lsystem::LSystem;
use super::surfaces::{BezierPatch, NurbsSurface};
use super::terrain::Terrain;
use super::tessellate::{MeshBuilder, check_resolution, resolution_for_tolerance};
use super::turtle::Turtle;
use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use limner_engine::error::{LimnerError, Result};
use limner_engine::pipeline::{FrameErrors, RenderStats};
use limner_engine::{Assets, Handle, Material, Mesh, Mesh3d, MeshMaterial, Topology, Transform};

/// How a curve component is drawn: `segments` straight pieces over its domain, colored
/// `color` (vertex colors, multiplied into the material's base color).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct CurveStyle {
    /// Line segments (1..=65536).
    pub segments: u32,
    /// Linear RGBA.
    pub color: Vec4,
}

impl Default for CurveStyle {
    fn default() -> Self {
        Self {
            segments: 64,
            color: Vec4::ONE,
        }
    }
}

/// How finely a surface component is tessellated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Resolution {
    /// `nu × nv` quads (per patch for [`Patches`]).
    Fixed(u32, u32),
    /// As many as the chordal tolerance needs (per surface or patch).
    Tolerance(f32),
}

/// The tessellation of a surface component.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct SurfaceStyle {
    /// Resolution.
    pub resolution: Resolution,
}

impl Default for SurfaceStyle {
    fn default() -> Self {
        Self {
            resolution: Resolution::Fixed(16, 16),
        }
    }
}

/// A set of Bézier patches drawn as one mesh (e.g. `Patches::teapot()`).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct Patches(pub Vec<BezierPatch>);

impl Patches {
    /// Newell's 32 teapot patches.
    pub fn teapot() -> Result<Self> {
        Ok(Self(super::teapot::teapot_patches()?))
    }

    /// The control nets of all patches as one line mesh.
    pub fn control_net_mesh(&self) -> Result<Mesh> {
        let (mut positions, mut indices) = (Vec::new(), Vec::new());
        for p in &self.0 {
            let first = positions.len() as u32;
            positions.extend(p.control_points());
            indices.extend(
                p.net_edges()
                    .iter()
                    .flat_map(|e| [e[0] + first, e[1] + first]),
            );
        }
        Mesh::lines(positions, &indices)
    }
}

/// An L-system grown `iterations` times and drawn by `turtle`, as lines or (with
/// `tube_sides`) as tubes of the turtle's width.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct LSystemModel {
    /// The rewriting system.
    pub system: LSystem,
    /// Rewriting steps.
    pub iterations: u32,
    /// How the string is drawn.
    pub turtle: Turtle,
    /// `Some(sides)`: tubes with that many sides; `None`: lines.
    pub tube_sides: Option<u32>,
}

impl LSystemModel {
    /// The mesh of the grown string.
    pub fn mesh(&self) -> Result<Mesh> {
        let drawing = self.turtle.draw(&self.system.expand(self.iterations))?;
        match self.tube_sides {
            Some(sides) => drawing.tube_mesh(sides),
            None => drawing.line_mesh(),
        }
    }
}

/// Draws the edges of the entity's mesh, in `color`, on a child entity (unlit lines),
/// pushed `offset` along the vertex normals so that they stay in front of the surface
/// they outline. Line meshes are drawn as they are.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Wireframe {
    /// Linear RGBA of the lines.
    pub color: Vec4,
    /// Distance along the normals (model units, finite).
    pub offset: f32,
}

impl Default for Wireframe {
    fn default() -> Self {
        Self {
            color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            offset: 0.002,
        }
    }
}

/// What the wireframe system remembers of an entity's wireframe.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct WireframeState {
    /// The child entity drawing the edges.
    pub child: Entity,
    /// Its line mesh.
    pub mesh: Handle<Mesh>,
    /// Its material.
    pub material: Handle<Material>,
    /// The source mesh and its version the edges were built from.
    pub source: (Handle<Mesh>, u32),
}

/// A polyline through `points` as a line mesh of one color.
pub fn polyline_mesh(points: &[Vec3], color: Vec4) -> Result<Mesh> {
    let indices: Vec<u32> = (1..points.len() as u32).flat_map(|i| [i - 1, i]).collect();
    Mesh::lines(points.to_vec(), &indices)?.with_colors(vec![color; points.len()])
}

fn curve_mesh(curve: &impl Curve, style: Option<&CurveStyle>) -> Result<Mesh> {
    let style = style.copied().unwrap_or_default();
    if !(1..=65536).contains(&style.segments) {
        return Err(LimnerError::InvalidParameter {
            name: "CurveStyle::segments",
            value: style.segments.to_string(),
            expected: "1..=65536",
        });
    }
    polyline_mesh(&curve.polyline(style.segments), style.color)
}

fn surface_mesh(
    surfaces: &[&dyn super::surfaces::Surface],
    style: Option<&SurfaceStyle>,
) -> Result<Mesh> {
    let style = style.copied().unwrap_or_default();
    let mut b = MeshBuilder::default();
    for s in surfaces {
        let (nu, nv) = match style.resolution {
            Resolution::Fixed(nu, nv) => (nu, nv),
            Resolution::Tolerance(t) => resolution_for_tolerance(*s, t)?,
        };
        let (nu, nv) = (check_resolution("nu", nu)?, check_resolution("nv", nv)?);
        b.append_grid(*s, nu, nv);
    }
    b.build()
}

/// The mesh an entity's modeling component produced, put into its `Mesh3d` (the asset
/// replaced in place, so the handle stays) or into a new one; or the error, for
/// `App::render` to return.
struct Installer<'a, 'w, 's> {
    commands: Commands<'w, 's>,
    meshes: ResMut<'a, Assets<Mesh>>,
    stats: ResMut<'a, RenderStats>,
    errors: ResMut<'a, FrameErrors>,
}

impl Installer<'_, '_, '_> {
    fn install(&mut self, entity: Entity, target: Option<&Mesh3d>, mesh: Result<Mesh>) {
        match mesh {
            Ok(mesh) => {
                self.stats.meshes_tessellated += 1;
                match target {
                    Some(m) if self.meshes.contains(m.0) => {
                        self.meshes.replace(m.0, mesh);
                    }
                    _ => {
                        let handle = self.meshes.add(mesh);
                        self.commands.entity(entity).insert(Mesh3d(handle));
                    }
                }
            }
            Err(e) => self.errors.push(e),
        }
    }
}

/// The curve components that changed this frame.
type CurveQuery<'w, 's, C> = Query<
    'w,
    's,
    (
        Entity,
        &'static C,
        Option<&'static CurveStyle>,
        Option<&'static Mesh3d>,
    ),
    Or<(Changed<C>, Changed<CurveStyle>)>,
>;

/// The surface components that changed this frame.
type SurfaceQuery<'w, 's, C> = Query<
    'w,
    's,
    (
        Entity,
        &'static C,
        Option<&'static SurfaceStyle>,
        Option<&'static Mesh3d>,
    ),
    Or<(Changed<C>, Changed<SurfaceStyle>)>,
>;

/// Modeling: (re)builds the mesh of every curve, surface, L-system and terrain component
/// that was added or changed since the last frame (see the module docs).
#[allow(clippy::too_many_arguments)]
pub(crate) fn build_models(
    commands: Commands,
    meshes: ResMut<Assets<Mesh>>,
    stats: ResMut<RenderStats>,
    errors: ResMut<FrameErrors>,
    bezier: CurveQuery<BezierCurve>,
    rational: CurveQuery<RationalBezierCurve>,
    bspline: CurveQuery<BSplineCurve>,
    nurbs: CurveQuery<NurbsCurve>,
    surfaces: SurfaceQuery<NurbsSurface>,
    patches: SurfaceQuery<Patches>,
    lsystems: Query<(Entity, &LSystemModel, Option<&Mesh3d>), Changed<LSystemModel>>,
    terrains: Query<(Entity, &Terrain, Option<&Mesh3d>), Changed<Terrain>>,
) {
    let mut out = Installer {
        commands,
        meshes,
        stats,
        errors,
    };
    for (e, c, style, m) in &bezier {
        out.install(e, m, curve_mesh(c, style));
    }
    for (e, c, style, m) in &rational {
        out.install(e, m, curve_mesh(c, style));
    }
    for (e, c, style, m) in &bspline {
        out.install(e, m, curve_mesh(c, style));
    }
    for (e, c, style, m) in &nurbs {
        out.install(e, m, curve_mesh(c, style));
    }
    for (e, s, style, m) in &surfaces {
        out.install(e, m, surface_mesh(&[s], style));
    }
    for (e, p, style, m) in &patches {
        let list: Vec<&dyn super::surfaces::Surface> =
            p.0.iter()
                .map(|p| p as &dyn super::surfaces::Surface)
                .collect();
        let mesh = if list.is_empty() {
            Err(LimnerError::TooFewControlPoints {
                shape: "Patches (patches)",
                got: 0,
                min: 1,
            })
        } else {
            surface_mesh(&list, style)
        };
        out.install(e, m, mesh);
    }
    for (e, l, m) in &lsystems {
        out.install(e, m, l.mesh());
    }
    for (e, t, m) in &terrains {
        out.install(e, m, t.mesh());
    }
}

/// The unique edges of `mesh` as a line mesh, pushed `offset` along the vertex normals
/// (line meshes keep their segments; points give nothing).
pub fn edge_mesh(mesh: &Mesh, offset: f32, color: Vec4) -> Result<Mesh> {
    if !offset.is_finite() {
        return Err(LimnerError::InvalidParameter {
            name: "Wireframe::offset",
            value: offset.to_string(),
            expected: "finite",
        });
    }
    let positions: Vec<Vec3> = mesh
        .positions()
        .iter()
        .zip(mesh.normals())
        .map(|(p, n)| *p + *n * offset)
        .collect();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for t in mesh.indices().chunks_exact(3) {
        let pairs: &[(u32, u32)] = match mesh.topology() {
            Topology::Triangles => &[(t[0], t[1]), (t[1], t[2]), (t[2], t[0])],
            Topology::Lines => &[(t[0], t[1])],
            Topology::Points => &[],
        };
        for &(a, b) in pairs {
            if a != b {
                edges.push((a.min(b), a.max(b)));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let indices: Vec<u32> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
    let n = positions.len();
    Mesh::lines(positions, &indices)?.with_colors(vec![color; n])
}

/// Modeling (after [`build_models`]): keeps each [`Wireframe`]'s child line mesh in step
/// with the entity's mesh asset (rebuilt when its handle or version changes, or the
/// wireframe's parameters do).
pub(crate) fn draw_wireframes(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<Material>>,
    mut stats: ResMut<RenderStats>,
    mut errors: ResMut<FrameErrors>,
    mut wired: Query<(Entity, Ref<Wireframe>, &Mesh3d, Option<&mut WireframeState>)>,
) {
    for (entity, wire, mesh3d, state) in &mut wired {
        let version = meshes.version(mesh3d.0).unwrap_or(0);
        let source = (mesh3d.0, version);
        if let Some(s) = &state
            && s.source == source
            && !wire.is_changed()
        {
            continue;
        }
        let Some(mesh) = meshes.get(mesh3d.0) else {
            continue; // Transform reports the missing asset.
        };
        let edges = match edge_mesh(mesh, wire.offset, wire.color) {
            Ok(m) => m,
            Err(e) => {
                errors.push(e);
                continue;
            }
        };
        stats.meshes_tessellated += 1;
        let unlit = Material {
            double_sided: true,
            ..Material::unlit(Vec4::ONE)
        };
        match state {
            Some(mut s) => {
                meshes.replace(s.mesh, edges);
                s.source = source;
            }
            None => {
                let mesh = meshes.add(edges);
                let material = materials.add(unlit);
                let child = commands
                    .spawn((
                        Mesh3d(mesh),
                        MeshMaterial(material),
                        Transform::IDENTITY,
                        ChildOf(entity),
                    ))
                    .id();
                commands.entity(entity).insert(WireframeState {
                    child,
                    mesh,
                    material,
                    source,
                });
            }
        }
    }
}
