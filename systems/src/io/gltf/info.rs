//! A readable description of a glTF file: what `limner info` prints.

use super::GltfFile;
use gltf::mesh::Mode;
use std::fmt::{self, Write as _};

/// One mesh: its name, primitive count and what it draws.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshSummary {
    /// Name (may be empty).
    pub name: String,
    /// Number of primitives.
    pub primitives: usize,
    /// Triangles over all primitives (strips and fans counted as the triangles they make).
    pub triangles: usize,
    /// Line segments and points, for line and point primitives.
    pub lines_and_points: usize,
}

/// The contents of a glTF file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileInfo {
    /// Generator string from `asset.generator`.
    pub generator: String,
    /// Scenes, with their root node count.
    pub scenes: Vec<(String, usize)>,
    /// The default scene's index.
    pub default_scene: Option<usize>,
    /// Node tree of the default scene, one line per node, indented by depth.
    pub node_tree: Vec<String>,
    /// Total nodes in the file.
    pub nodes: usize,
    /// Meshes.
    pub meshes: Vec<MeshSummary>,
    /// Triangles drawn by the default scene (instanced meshes counted per instance).
    pub scene_triangles: usize,
    /// Materials: name, alpha mode, which texture slots are used.
    pub materials: Vec<String>,
    /// Textures: image size and sampler.
    pub textures: Vec<String>,
    /// Cameras: kind and parameters.
    pub cameras: Vec<String>,
    /// Lights (`KHR_lights_punctual`): kind, color, intensity.
    pub lights: Vec<String>,
    /// Animations: name, channel count, duration in seconds.
    pub animations: Vec<String>,
    /// Skins: name and joint count.
    pub skins: Vec<String>,
    /// Extensions used.
    pub extensions_used: Vec<String>,
}

fn triangles_of(p: &gltf::Primitive) -> (usize, usize) {
    let n = p
        .indices()
        .map(|a| a.count())
        .or_else(|| p.get(&gltf::Semantic::Positions).map(|a| a.count()))
        .unwrap_or(0);
    match p.mode() {
        Mode::Triangles => (n / 3, 0),
        Mode::TriangleStrip | Mode::TriangleFan => (n.saturating_sub(2), 0),
        Mode::Lines => (0, n / 2),
        Mode::LineStrip => (0, n.saturating_sub(1)),
        Mode::LineLoop => (0, n),
        Mode::Points => (0, n),
    }
}

fn name(n: Option<&str>) -> String {
    n.map_or_else(String::new, |s| format!(" {s:?}"))
}

pub(super) fn describe(file: &GltfFile) -> FileInfo {
    let doc = &file.document;
    let meshes: Vec<MeshSummary> = doc
        .meshes()
        .map(|m| {
            let (t, l) = m
                .primitives()
                .map(|p| triangles_of(&p))
                .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
            MeshSummary {
                name: m.name().unwrap_or_default().to_owned(),
                primitives: m.primitives().len(),
                triangles: t,
                lines_and_points: l,
            }
        })
        .collect();
    let mut node_tree = Vec::new();
    let mut scene_triangles = 0;
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    if let Some(scene) = &scene {
        let mut stack: Vec<(gltf::Node, usize)> = scene.nodes().map(|n| (n, 0)).collect();
        stack.reverse();
        let mut seen = std::collections::HashSet::new();
        while let Some((node, depth)) = stack.pop() {
            if !seen.insert(node.index()) {
                continue;
            }
            let mut line = format!(
                "{}nodes[{}]{}",
                "  ".repeat(depth),
                node.index(),
                name(node.name())
            );
            if let Some(m) = node.mesh() {
                scene_triangles += meshes[m.index()].triangles;
                let _ = write!(line, " mesh {}", m.index());
            }
            if let Some(c) = node.camera() {
                let _ = write!(line, " camera {}", c.index());
            }
            if let Some(l) = node.light() {
                let _ = write!(line, " light {}", l.index());
            }
            if let Some(s) = node.skin() {
                let _ = write!(line, " skin {}", s.index());
            }
            node_tree.push(line);
            let children: Vec<_> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, depth + 1)));
        }
    }
    let materials = doc
        .materials()
        .map(|m| {
            let pbr = m.pbr_metallic_roughness();
            let mut slots = Vec::new();
            for (slot, used) in [
                ("baseColor", pbr.base_color_texture().is_some()),
                (
                    "metallicRoughness",
                    pbr.metallic_roughness_texture().is_some(),
                ),
                ("normal", m.normal_texture().is_some()),
                ("occlusion", m.occlusion_texture().is_some()),
                ("emissive", m.emissive_texture().is_some()),
            ] {
                if used {
                    slots.push(slot);
                }
            }
            format!(
                "{}{} alpha {:?}{}{} base {:?} metallic {} roughness {} textures [{}]",
                m.index().unwrap_or(0),
                name(m.name()),
                m.alpha_mode(),
                if m.double_sided() {
                    " double-sided"
                } else {
                    ""
                },
                if m.unlit() { " unlit" } else { "" },
                pbr.base_color_factor(),
                pbr.metallic_factor(),
                pbr.roughness_factor(),
                slots.join(", ")
            )
        })
        .collect();
    let textures = doc
        .textures()
        .map(|t| {
            let image = &file.images[t.source().index()];
            let s = super::materials::sampler(&t.sampler());
            format!(
                "{}{} image {} ({}x{}) wrap {:?}/{:?} filter {:?}",
                t.index(),
                name(t.name()),
                t.source().index(),
                image.width,
                image.height,
                s.wrap_u,
                s.wrap_v,
                s.filter
            )
        })
        .collect();
    let cameras = doc
        .cameras()
        .map(|c| match c.projection() {
            gltf::camera::Projection::Perspective(p) => format!(
                "{}{} perspective yfov {:.4} aspect {} znear {} zfar {}",
                c.index(),
                name(c.name()),
                p.yfov(),
                p.aspect_ratio().map_or("-".into(), |a| a.to_string()),
                p.znear(),
                p.zfar().map_or("inf".into(), |f| f.to_string())
            ),
            gltf::camera::Projection::Orthographic(o) => format!(
                "{}{} orthographic xmag {} ymag {} znear {} zfar {}",
                c.index(),
                name(c.name()),
                o.xmag(),
                o.ymag(),
                o.znear(),
                o.zfar()
            ),
        })
        .collect();
    let lights = doc
        .lights()
        .into_iter()
        .flatten()
        .map(|l| {
            format!(
                "{}{} {} color {:?} intensity {} range {}",
                l.index(),
                name(l.name()),
                match l.kind() {
                    gltf::khr_lights_punctual::Kind::Directional => "directional".to_owned(),
                    gltf::khr_lights_punctual::Kind::Point => "point".to_owned(),
                    gltf::khr_lights_punctual::Kind::Spot {
                        inner_cone_angle,
                        outer_cone_angle,
                    } => format!("spot cone {inner_cone_angle:.3}..{outer_cone_angle:.3}"),
                },
                l.color(),
                l.intensity(),
                l.range().map_or("inf".into(), |r| r.to_string())
            )
        })
        .collect();
    let animations = doc
        .animations()
        .map(|a| {
            let duration = a
                .samplers()
                .filter_map(|s| s.input().max())
                .filter_map(|v| v.as_array()?.first()?.as_f64())
                .fold(0.0, f64::max);
            format!(
                "{}{} {} channels, {:.3} s",
                a.index(),
                name(a.name()),
                a.channels().count(),
                duration
            )
        })
        .collect();
    let skins = doc
        .skins()
        .map(|s| {
            format!(
                "{}{} {} joints",
                s.index(),
                name(s.name()),
                s.joints().len()
            )
        })
        .collect();
    FileInfo {
        generator: doc.as_json().asset.generator.clone().unwrap_or_default(),
        scenes: doc
            .scenes()
            .map(|s| (s.name().unwrap_or_default().to_owned(), s.nodes().len()))
            .collect(),
        default_scene: scene.map(|s| s.index()),
        node_tree,
        nodes: doc.nodes().len(),
        meshes,
        scene_triangles,
        materials,
        textures,
        cameras,
        lights,
        animations,
        skins,
        extensions_used: doc.extensions_used().map(str::to_owned).collect(),
    }
}

impl fmt::Display for FileInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "generator: {}", self.generator)?;
        writeln!(f, "extensions used: [{}]", self.extensions_used.join(", "))?;
        writeln!(
            f,
            "scenes: {} (default {:?})",
            self.scenes.len(),
            self.default_scene
        )?;
        for (i, (n, roots)) in self.scenes.iter().enumerate() {
            writeln!(f, "  {i} {n:?}: {roots} root nodes")?;
        }
        writeln!(f, "nodes: {} (default scene tree below)", self.nodes)?;
        for line in &self.node_tree {
            writeln!(f, "  {line}")?;
        }
        writeln!(f, "meshes: {}", self.meshes.len())?;
        for (i, m) in self.meshes.iter().enumerate() {
            write!(
                f,
                "  {i} {:?}: {} primitives, {} triangles",
                m.name, m.primitives, m.triangles
            )?;
            if m.lines_and_points > 0 {
                write!(f, ", {} lines/points", m.lines_and_points)?;
            }
            writeln!(f)?;
        }
        writeln!(
            f,
            "triangles in the default scene: {}",
            self.scene_triangles
        )?;
        for (title, items) in [
            ("materials", &self.materials),
            ("textures", &self.textures),
            ("cameras", &self.cameras),
            ("lights", &self.lights),
            ("animations", &self.animations),
            ("skins", &self.skins),
        ] {
            writeln!(f, "{title}: {}", items.len())?;
            for item in items {
                writeln!(f, "  {item}")?;
            }
        }
        Ok(())
    }
}
