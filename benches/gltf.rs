//! Rendering two sample models at 1280×720 on the CPU pipeline (load excluded): Duck (4212
//! triangles, one texture) and CesiumMilkTruck (3624 triangles, 4 materials, animated).

use criterion::{Criterion, criterion_group, criterion_main};
use limner::systems::io::gltf::{CameraChoice, SpawnOptions, load};

fn bench_models(c: &mut Criterion) {
    let mut group = c.benchmark_group("gltf_1280x720");
    for (name, rel) in [
        ("duck", "Duck/glTF/Duck.gltf"),
        (
            "cesium_milk_truck",
            "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
        ),
    ] {
        let path = format!("{}/tests/assets/gltf/{rel}", env!("CARGO_MANIFEST_DIR"));
        let mut app = limner::cpu_app(1280, 720).expect("app");
        load(
            &mut app,
            &path,
            &SpawnOptions::default(),
            CameraChoice::FileOrAuto,
        )
        .expect("load");
        group.bench_function(name, |b| {
            b.iter(|| {
                app.update(1.0 / 30.0).expect("update");
                app.render().expect("render").color().len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_models);
criterion_main!(benches);
