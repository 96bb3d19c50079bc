//! A 3D turtle (ABOP ch. 1.5): reads an L-system string as drawing commands. Its state is a
//! position and an orthonormal frame — heading `H`, left `L`, up `U` (`H × L = U`) — plus a
//! line width and a color index; `[` and `]` push and pop the whole state, which is what
//! gives bracketed L-systems their branches.
//!
//! | symbol | action |
//! |---|---|
//! | `F`, `G` | move one step along `H`, drawing a segment |
//! | `f` | move one step without drawing |
//! | `+` / `-` | turn left / right about `U` (counter-clockwise seen from `U` for `+`) |
//! | `&` / `^` | pitch down / up about `L` |
//! | `\` / `/` | roll left / right about `H` |
//! | `\|` | turn around (180° about `U`) |
//! | `[` / `]` | push / pop the state |
//! | `!` | multiply the width by `width_factor` |
//! | `'` | next color |
//!
//! Other symbols are ignored (they only steer the rewriting). The frame is kept in `f64` and
//! re-orthonormalized after every turn, so a Hilbert curve's 90° turns land on the grid to
//! within 1e-12 after thousands of steps.

use glam::{DVec3, Vec2, Vec3, Vec4};
use limner_engine::Mesh;
use limner_engine::error::{LimnerError, Result};
use std::f32::consts::TAU;

/// How the turtle moves: step length, turning angle, starting width and how it thins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turtle {
    /// Length of one `F` (finite, > 0).
    pub step: f32,
    /// Angle of one turn, pitch or roll, in radians (finite).
    pub angle: f32,
    /// Starting line (or tube) width (finite, ≥ 0).
    pub width: f32,
    /// Factor applied to the width by `!` (finite, > 0).
    pub width_factor: f32,
    /// Starting position.
    pub origin: Vec3,
    /// Starting heading (normalized here; must not be parallel to `up`).
    pub heading: Vec3,
    /// Starting up direction (made orthogonal to the heading).
    pub up: Vec3,
}

impl Default for Turtle {
    /// Step 1, 90°, width 0.1 thinning by 0.7, at the origin heading +X with +Z up (so a
    /// 2D curve is drawn in the XY plane, turning counter-clockwise for `+`).
    fn default() -> Self {
        Self {
            step: 1.0,
            angle: std::f32::consts::FRAC_PI_2,
            width: 0.1,
            width_factor: 0.7,
            origin: Vec3::ZERO,
            heading: Vec3::X,
            up: Vec3::Z,
        }
    }
}

impl Turtle {
    /// A turtle with this step and angle (in degrees), otherwise [`Turtle::default`].
    pub fn new(step: f32, angle_degrees: f32) -> Self {
        Self {
            step,
            angle: angle_degrees.to_radians(),
            ..Self::default()
        }
    }

    /// A turtle growing upwards (+Y heading, +Z up): for plants.
    pub fn growing_up(step: f32, angle_degrees: f32) -> Self {
        Self {
            heading: Vec3::Y,
            up: Vec3::Z,
            ..Self::new(step, angle_degrees)
        }
    }
}

/// One drawn segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start.
    pub a: Vec3,
    /// End.
    pub b: Vec3,
    /// Width when it was drawn.
    pub width: f32,
    /// Bracket depth (0 on the trunk).
    pub depth: u32,
    /// Color index (incremented by `'`).
    pub color: u32,
}

#[derive(Debug, Clone, Copy)]
struct State {
    pos: DVec3,
    h: DVec3,
    l: DVec3,
    u: DVec3,
    width: f64,
    color: u32,
}

/// Rotates `(a, b)` in their plane by `angle`: `a` moves towards `b`.
fn rotate(a: DVec3, b: DVec3, angle: f64) -> (DVec3, DVec3) {
    let (s, c) = angle.sin_cos();
    (a * c + b * s, b * c - a * s)
}

impl State {
    fn orthonormalize(&mut self) {
        self.h = self.h.normalize();
        self.l = (self.l - self.h * self.l.dot(self.h)).normalize();
        self.u = self.h.cross(self.l);
    }
}

/// What the turtle drew: its segments, in drawing order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TurtleDrawing {
    /// The segments.
    pub segments: Vec<Segment>,
}

fn check(name: &'static str, value: f32, ok: bool, expected: &'static str) -> Result<()> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(LimnerError::InvalidParameter {
            name,
            value: value.to_string(),
            expected,
        })
    }
}

impl Turtle {
    /// Draws `commands`. Fails on invalid turtle parameters or a `]` without its `[`.
    pub fn draw(&self, commands: &str) -> Result<TurtleDrawing> {
        check("step", self.step, self.step > 0.0, "finite and > 0")?;
        check("angle", self.angle, true, "finite")?;
        check("width", self.width, self.width >= 0.0, "finite and >= 0")?;
        check(
            "width_factor",
            self.width_factor,
            self.width_factor > 0.0,
            "finite and > 0",
        )?;
        let (h, up) = (self.heading.as_dvec3(), self.up.as_dvec3());
        let (Some(h), true) = (h.try_normalize(), self.origin.is_finite()) else {
            return Err(LimnerError::InvalidParameter {
                name: "heading",
                value: self.heading.to_string(),
                expected: "a finite non-zero direction (and a finite origin)",
            });
        };
        let Some(l) = up.cross(h).try_normalize() else {
            return Err(LimnerError::InvalidParameter {
                name: "up",
                value: self.up.to_string(),
                expected: "a finite direction not parallel to the heading",
            });
        };
        let mut s = State {
            pos: self.origin.as_dvec3(),
            h,
            l,
            u: h.cross(l),
            width: self.width as f64,
            color: 0,
        };
        let (step, angle) = (self.step as f64, self.angle as f64);
        let mut stack: Vec<State> = Vec::new();
        let mut out = TurtleDrawing::default();
        for (i, c) in commands.chars().enumerate() {
            match c {
                'F' | 'G' | 'f' => {
                    let next = s.pos + s.h * step;
                    if c != 'f' {
                        out.segments.push(Segment {
                            a: s.pos.as_vec3(),
                            b: next.as_vec3(),
                            width: s.width as f32,
                            depth: stack.len() as u32,
                            color: s.color,
                        });
                    }
                    s.pos = next;
                }
                '+' | '-' | '|' => {
                    let a = match c {
                        '+' => angle,
                        '-' => -angle,
                        _ => std::f64::consts::PI,
                    };
                    (s.h, s.l) = rotate(s.h, s.l, a);
                    s.orthonormalize();
                }
                '&' | '^' => {
                    let a = if c == '&' { angle } else { -angle };
                    // Pitch down: the heading dips towards −U.
                    (s.h, s.u) = rotate(s.h, -s.u, a);
                    s.u = -s.u;
                    s.orthonormalize();
                }
                '\\' | '/' => {
                    let a = if c == '\\' { angle } else { -angle };
                    (s.l, s.u) = rotate(s.l, s.u, a);
                    s.orthonormalize();
                }
                '[' => stack.push(s),
                ']' => {
                    s = stack.pop().ok_or(LimnerError::InvalidParameter {
                        name: "turtle commands",
                        value: format!("']' at {i} without '['"),
                        expected: "balanced brackets",
                    })?;
                }
                '!' => s.width *= self.width_factor as f64,
                '\'' => s.color += 1,
                _ => {}
            }
        }
        Ok(out)
    }
}

/// Eight colors for `'`, from bark brown to leaf greens (linear RGB).
const PALETTE: [Vec4; 8] = [
    Vec4::new(0.30, 0.16, 0.06, 1.0),
    Vec4::new(0.36, 0.22, 0.08, 1.0),
    Vec4::new(0.20, 0.35, 0.06, 1.0),
    Vec4::new(0.10, 0.45, 0.08, 1.0),
    Vec4::new(0.08, 0.55, 0.12, 1.0),
    Vec4::new(0.25, 0.65, 0.10, 1.0),
    Vec4::new(0.55, 0.70, 0.10, 1.0),
    Vec4::new(0.80, 0.75, 0.20, 1.0),
];

impl TurtleDrawing {
    /// The segments as a line mesh, two vertices each, colored by color index.
    pub fn line_mesh(&self) -> Result<Mesh> {
        let mut positions = Vec::with_capacity(self.segments.len() * 2);
        let mut colors = Vec::with_capacity(self.segments.len() * 2);
        for s in &self.segments {
            positions.extend([s.a, s.b]);
            let c = PALETTE[(s.color as usize).min(PALETTE.len() - 1)];
            colors.extend([c, c]);
        }
        let indices: Vec<u32> = (0..positions.len() as u32).collect();
        Mesh::lines(positions, &indices)?.with_colors(colors)
    }

    /// The segments as tubes: an open cylinder of `sides` faces (3..=64) per segment, of
    /// diameter the segment's width, with radial normals and vertex colors. Segments of
    /// zero width or length are left out.
    pub fn tube_mesh(&self, sides: u32) -> Result<Mesh> {
        if !(3..=64).contains(&sides) {
            return Err(LimnerError::InvalidParameter {
                name: "sides",
                value: sides.to_string(),
                expected: "3..=64",
            });
        }
        let (mut p, mut n, mut uv, mut col, mut idx) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for s in &self.segments {
            let axis = s.b - s.a;
            let r = 0.5 * s.width;
            let Some(dir) = axis.try_normalize() else {
                continue;
            };
            if r <= 0.0 {
                continue;
            }
            let e1 = dir.any_orthonormal_vector();
            let e2 = dir.cross(e1);
            let first = p.len() as u32;
            let c = PALETTE[(s.color as usize).min(PALETTE.len() - 1)];
            for k in 0..=sides {
                let t = k as f32 / sides as f32;
                let (sn, cs) = (t * TAU).sin_cos();
                let radial = e1 * cs + e2 * sn;
                for (end, v) in [(s.a, 0.0), (s.b, 1.0)] {
                    p.push(end + radial * r);
                    n.push(radial);
                    uv.push(Vec2::new(t, v));
                    col.push(c);
                }
            }
            for k in 0..sides {
                let (a0, b0) = (first + 2 * k, first + 2 * k + 1);
                let (a1, b1) = (a0 + 2, b0 + 2);
                // Counter-clockwise seen from outside: around e1 → e2 is counter-clockwise
                // seen from +dir, so go (a0, a1, b1) and (a0, b1, b0).
                idx.extend_from_slice(&[a0, a1, b1, a0, b1, b0]);
            }
        }
        Mesh::new(p, idx)?
            .with_normals(n)?
            .with_uvs(uv)?
            .with_colors(col)
    }

    /// The bounding box of all segment ends (`None` when nothing was drawn).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.segments.iter().flat_map(|s| [s.a, s.b]);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}
