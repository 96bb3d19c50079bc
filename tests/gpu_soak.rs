//! Long runs and device loss on the GPU backend (lavapipe in CI): 2 000 frames of a scene
//! whose meshes and textures come and go, with what the backend holds on the device
//! bounded; a destroyed device (`wgpu::Device::destroy`, as a lost one) gives a typed error
//! and a new `App` renders afterwards.

#![cfg(feature = "gpu")]

mod common;

use limner::prelude::*;
use limner::systems::gpu::{GpuContext, GpuState};

/// A cube and a textured quad, a camera and a light.
fn build(app: &mut App) -> (Entity, Handle<Mesh>) {
    let cube = app.add_mesh(shapes::cube(1.0).unwrap());
    let spinner = app.spawn((
        Mesh3d(cube),
        Transform::from_xyz(0.0, 0.5, 0.0),
        Spin {
            axis: Vec3::Y,
            speed: 1.0,
        },
    ));
    app.spawn((
        Light::directional(0.8).with_shadows(ShadowSettings::with_map_size(64)),
        Transform::IDENTITY.looking_to(Vec3::new(0.3, -1.0, -0.4), Vec3::Y),
    ));
    app.spawn((
        Camera::perspective(0.9, 0.1, 50.0).unwrap(),
        Transform::from_xyz(0.0, 2.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    (spinner, cube)
}

#[test]
fn two_thousand_frames_recycle_the_device_buffers() {
    let Some(mut app) = common::gpu::gpu_app(32, 24) else {
        return;
    };
    let (_, cube) = build(&mut app);
    let mut extra: Option<(Entity, Handle<Mesh>, Handle<Texture>)> = None;
    let mut bound = None;
    for frame in 0..2000u32 {
        let world = app.world_mut();
        // Every 10th frame a textured quad with its own new mesh and texture replaces the
        // last one, whose assets are removed; every 25th the cube's mesh is replaced.
        if frame % 10 == 0 {
            if let Some((e, mesh, texture)) = extra.take() {
                world.despawn(e);
                world.resource_mut::<Assets<Mesh>>().remove(mesh);
                world.resource_mut::<Assets<Texture>>().remove(texture);
            }
            let texture = Texture::checker(2, 2 + frame % 4, [200; 4], [20, 40, 80, 255]).unwrap();
            let texture = world.resource_mut::<Assets<Texture>>().add(texture);
            let mesh = shapes::plane(1.0 + (frame % 3) as f32, 1.0).unwrap();
            let mesh = world.resource_mut::<Assets<Mesh>>().add(mesh);
            let material = world.resource_mut::<Assets<Material>>().add(Material {
                base_color_texture: Some(texture.into()),
                ..Material::default()
            });
            let e = world
                .spawn((
                    Mesh3d(mesh),
                    MeshMaterial(material),
                    Transform::from_xyz(0.0, 0.0, 0.5),
                ))
                .id();
            extra = Some((e, mesh, texture));
        }
        if frame % 25 == 0 {
            let size = 0.5 + (frame % 4) as f32 * 0.2;
            world
                .resource_mut::<Assets<Mesh>>()
                .replace(cube, shapes::cube(size).unwrap());
        }
        app.update(1.0 / 60.0).unwrap();
        app.render()
            .unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        let resident = app.world().resource::<GpuState>().resident();
        if frame == 100 {
            bound = Some(resident);
        }
        if let Some(b) = bound {
            // The cube (smooth and maybe flat), the quad, the ground-free scene: what the
            // frame draws, not what it ever drew.
            assert!(
                resident.meshes <= b.meshes.max(2) + 1
                    && resident.textures <= 2
                    && resident.bind_groups <= 4
                    && resident.storage_bytes == b.storage_bytes,
                "frame {frame}: {resident:?} (at frame 100: {b:?})"
            );
        }
    }
    println!(
        "GPU soak: 2000 frames, resident at the end {:?}",
        app.world().resource::<GpuState>().resident()
    );
}

#[test]
fn a_lost_device_is_an_error_and_a_new_app_renders() {
    let Some(mut app) = common::gpu::gpu_app(32, 24) else {
        return;
    };
    build(&mut app);
    app.render().unwrap();
    let ctx = app.world().resource::<GpuContext>().clone();
    ctx.device.destroy();
    let err = app.render().unwrap_err();
    assert!(
        err.to_string().contains("GPU") || err.to_string().contains("errors in this frame"),
        "{err}"
    );
    // Every later frame fails the same way: no panic, no hang.
    for _ in 0..3 {
        assert!(app.render().is_err());
    }
    drop(app);
    let mut fresh = common::gpu::gpu_app(32, 24).expect("a second device");
    build(&mut fresh);
    let frame = fresh.render().unwrap();
    assert!(frame.color().chunks_exact(4).any(|p| p[..3] != [0, 0, 0]));
}
