//! Curves from control points, each drawn by the Modeling stage from its component: a
//! cubic Bézier curve, a uniform cubic B-spline and the exact NURBS circle, with their
//! control polygons. Writes `curves.png` into the current directory (`--fast` or
//! `LIMNER_EXAMPLE_FAST=1`: a small image). Run with `cargo run --release --example curves`.

use limner::modeling::live::polyline_mesh;
use limner::modeling::{BSplineCurve, BezierCurve, CurveStyle, NurbsCurve};
use limner::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `--fast` (what CI passes every example) or LIMNER_EXAMPLE_FAST: a small, quick render.
    let fast = std::env::args().any(|a| a == "--fast")
        || std::env::var_os("LIMNER_EXAMPLE_FAST").is_some();
    let (w, h) = if fast { (192, 108) } else { (960, 540) };
    let mut app = limner::cpu_app(w, h)?;
    let unlit = app.add_material(Material::unlit(Vec4::ONE));
    let grey = Vec4::new(0.45, 0.45, 0.5, 1.0);
    let draw_polygon = |app: &mut limner::engine::App, points: &[Vec3], at: Vec3| {
        let mesh = app.add_mesh(polyline_mesh(points, grey)?);
        app.spawn((
            Mesh3d(mesh),
            MeshMaterial(unlit),
            Transform::from_translation(at),
        ));
        Ok::<_, limner::LimnerError>(())
    };

    let bezier_points = vec![
        Vec3::new(-1.5, -1.0, 0.0),
        Vec3::new(-1.0, 1.5, 0.0),
        Vec3::new(1.0, -1.5, 0.0),
        Vec3::new(1.5, 1.0, 0.0),
    ];
    let left = Vec3::new(-3.9, 0.0, 0.0);
    draw_polygon(&mut app, &bezier_points, left)?;
    app.spawn((
        BezierCurve::new(bezier_points)?,
        CurveStyle {
            segments: 128,
            color: Vec4::new(1.0, 0.35, 0.1, 1.0),
        },
        MeshMaterial(unlit),
        Transform::from_translation(left),
    ));

    let spline_points = vec![
        Vec3::new(-1.6, -1.2, 0.0),
        Vec3::new(-1.2, 1.2, 0.0),
        Vec3::new(-0.4, -0.6, 0.0),
        Vec3::new(0.2, 1.4, 0.0),
        Vec3::new(0.9, -1.3, 0.0),
        Vec3::new(1.6, 1.0, 0.0),
    ];
    draw_polygon(&mut app, &spline_points, Vec3::ZERO)?;
    app.spawn((
        BSplineCurve::uniform(3, spline_points)?,
        CurveStyle {
            segments: 128,
            color: Vec4::new(0.2, 0.8, 0.3, 1.0),
        },
        MeshMaterial(unlit),
        Transform::IDENTITY,
    ));

    let circle = NurbsCurve::circle(1.3)?;
    let right = Vec3::new(3.9, 0.0, 0.0);
    draw_polygon(&mut app, &circle.control_points(), right)?;
    app.spawn((
        circle,
        CurveStyle {
            segments: 128,
            color: Vec4::new(0.25, 0.55, 1.0, 1.0),
        },
        MeshMaterial(unlit),
        Transform::from_translation(right),
    ));

    app.spawn((
        Camera::orthographic(6.4, 0.1, 10.0)?.with_clear_color(Vec4::new(0.04, 0.04, 0.06, 1.0)),
        Transform::from_xyz(0.0, 0.0, 5.0),
    ));
    let frame = app.render()?;
    let path = std::env::current_dir()?.join("curves.png");
    frame.save_png(&path)?;
    println!("wrote {} ({w}x{h})", path.display());
    Ok(())
}
