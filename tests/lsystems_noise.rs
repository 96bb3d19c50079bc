//! L-systems and the turtle, Perlin noise, terrain and procedural textures (book ch. 10).

use limner::LimnerError;
use limner::engine::Topology;
use limner::modeling::noise::{Fractal, Perlin, fbm3, turbulence2};
use limner::modeling::{
    LSystem, Procedural, Terrain, Turtle, perlin2, perlin3, procedural_texture,
};
use limner::prelude::*;
use std::collections::HashSet;

#[test]
fn lsystem_strings_have_the_known_lengths() {
    // Lindenmayer's algae: A → AB, B → A grows as the Fibonacci numbers.
    let algae = LSystem::new("A", &[('A', "AB"), ('B', "A")]).unwrap();
    assert_eq!(algae.expand(0), "A");
    assert_eq!(algae.expand(1), "AB");
    assert_eq!(algae.expand(4), "ABAABABA");
    let koch = LSystem::koch_curve();
    let hilbert = LSystem::hilbert_curve();
    let plant = LSystem::fractal_plant();
    for n in 0..=6u32 {
        let p4 = 4usize.pow(n);
        assert_eq!(koch.expand(n).len(), (7 * p4 - 4) / 3, "koch {n}");
        let h = hilbert.expand(n);
        assert_eq!(h.len(), 1 + 10 * (p4 - 1) / 3, "hilbert {n}");
        assert_eq!(h.matches('F').count(), p4 - 1);
        assert_eq!(
            plant.expand(n).len(),
            (17 * p4 - 3 * 2usize.pow(n) - 11) / 3,
            "plant {n}"
        );
    }
    assert_eq!(koch.expand(1), "F+F--F+F");
}

#[test]
fn fibonacci_lengths_of_algae() {
    let algae = LSystem::new("A", &[('A', "AB"), ('B', "A")]).unwrap();
    let fib: Vec<usize> = (0..25)
        .scan((1usize, 2usize), |s, _| {
            let v = s.0;
            *s = (s.1, s.0 + s.1);
            Some(v)
        })
        .collect();
    for (n, f) in fib.iter().enumerate() {
        assert_eq!(algae.expand(n as u32).len(), *f, "n = {n}");
    }
}

#[test]
fn stochastic_lsystems_are_deterministic_for_a_seed() {
    let a = LSystem::stochastic_bush(7);
    let b = LSystem::stochastic_bush(7);
    let c = LSystem::stochastic_bush(8);
    assert_eq!(a.expand(5), b.expand(5));
    assert_ne!(a.expand(5), c.expand(5));
    // Every F was replaced by one of the three bodies: F counts per step are 5, 3 or 3.
    let one = a.expand(1);
    assert!(
        ["F[+F]F[-F]F", "F[+F]F", "F[-F]F"].contains(&one.as_str()),
        "{one}"
    );
    // Over many seeds all three choices appear, in roughly equal shares.
    let mut seen = std::collections::HashMap::new();
    for seed in 0..300 {
        *seen
            .entry(LSystem::stochastic_bush(seed).expand(1))
            .or_insert(0) += 1;
    }
    assert_eq!(seen.len(), 3);
    assert!(seen.values().all(|&k| k > 60), "{seen:?}");
}

#[test]
fn strict_mode_rejects_unknown_symbols_and_bad_rules_fail() {
    let e = LSystem::new("F", &[('F', "F+Q")])
        .unwrap()
        .strict()
        .unwrap_err();
    assert_eq!(
        e,
        LimnerError::UnknownSymbol {
            symbol: 'Q',
            position: 2,
            place: "the rule for 'F'".into()
        }
    );
    assert!(
        LSystem::new("X", &[('X', "F[+X]")])
            .unwrap()
            .strict()
            .unwrap()
            .is_strict()
    );
    assert!(LSystem::fractal_plant().strict().is_ok());
    assert!(matches!(
        LSystem::new("F[", &[]),
        Err(LimnerError::InvalidParameter { .. })
    ));
    assert!(matches!(
        LSystem::new("F", &[('F', "]F[")]),
        Err(LimnerError::InvalidParameter { .. })
    ));
    assert!(matches!(
        LSystem::new("", &[]),
        Err(LimnerError::InvalidParameter { .. })
    ));
    assert!(LSystem::new("F", &[('F', "FF"), ('F', "F")]).is_err());
    assert!(LSystem::stochastic("F", &[('F', "FF", 0.0)], 1).is_err());
}

#[test]
fn the_turtle_draws_the_hilbert_curve_on_the_grid() {
    for n in 1..=5u32 {
        let d = Turtle::new(1.0, 90.0)
            .draw(&LSystem::hilbert_curve().expand(n))
            .unwrap();
        let side = 2usize.pow(n);
        assert_eq!(d.segments.len(), side * side - 1);
        // Connected, unit steps, and the vertices are the side² grid cells, each once.
        let mut cells = HashSet::new();
        for (k, s) in d.segments.iter().enumerate() {
            assert!(((s.b - s.a).length() - 1.0).abs() < 1e-5);
            if k > 0 {
                assert!((s.a - d.segments[k - 1].b).length() < 1e-5);
            }
            for p in [s.a, s.b] {
                let q = p.round();
                assert!((p - q).length() < 1e-4 && p.z == 0.0);
                cells.insert((q.x as i64, q.y as i64));
            }
        }
        assert_eq!(cells.len(), side * side);
        let (lo, hi) = d.bounds().unwrap();
        assert!(((hi - lo).x - (side - 1) as f32).abs() < 1e-4);
    }
}

#[test]
fn the_turtle_turns_pitches_rolls_and_branches() {
    let t = Turtle::new(2.0, 90.0);
    // + turns counter-clockwise about up (+Z): +X → +Y.
    let d = t.draw("F+F").unwrap();
    assert!((d.segments[1].b - Vec3::new(2.0, 2.0, 0.0)).length() < 1e-6);
    // & pitches down (towards −up), ^ up.
    let d = t.draw("&F").unwrap();
    assert!((d.segments[0].b - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
    let d = t.draw("^F").unwrap();
    assert!((d.segments[0].b - Vec3::new(0.0, 0.0, 2.0)).length() < 1e-6);
    // Rolling then turning turns about the rolled up vector.
    let d = t.draw("\\+F").unwrap();
    assert!((d.segments[0].b.x).abs() < 1e-6 && (d.segments[0].b.length() - 2.0).abs() < 1e-6);
    // Brackets restore position, heading, width; f moves without drawing; | turns around.
    let d = t.draw("F[+F!F]F f|F").unwrap();
    assert_eq!(d.segments.len(), 5);
    assert_eq!(d.segments[1].depth, 1);
    assert!((d.segments[3].a - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6);
    assert!(d.segments[2].width < d.segments[1].width);
    assert!((d.segments[4].b - Vec3::new(4.0, 0.0, 0.0)).length() < 1e-6);
    assert!(t.draw("F]").is_err());
    assert!(Turtle { step: 0.0, ..t }.draw("F").is_err());
    assert!(
        Turtle {
            heading: Vec3::Z,
            ..t
        }
        .draw("F")
        .is_err()
    );
    // Lines and tubes.
    let plant = Turtle::growing_up(0.1, 25.0)
        .draw(&LSystem::fractal_plant().expand(3))
        .unwrap();
    let lines = plant.line_mesh().unwrap();
    assert_eq!(lines.topology(), Topology::Lines);
    assert_eq!(lines.triangle_count(), plant.segments.len());
    let tubes = Turtle {
        width: 0.02,
        ..Turtle::growing_up(0.1, 25.0)
    }
    .draw(&LSystem::fractal_plant().expand(2))
    .unwrap()
    .tube_mesh(6)
    .unwrap();
    assert_eq!(
        tubes.triangle_count(),
        LSystem::fractal_plant().expand(2).matches('F').count() * 12
    );
}

#[test]
fn perlin_noise_is_zero_at_lattice_points() {
    for seed in [0, 1, 42, 0xdead_beef] {
        let g = Perlin::new(seed);
        for x in -5..5 {
            for y in -5..5 {
                for z in -3..3 {
                    let p = Vec3::new(x as f32, y as f32, z as f32);
                    assert_eq!(g.noise3(p), 0.0);
                    assert_eq!(perlin3(p, seed), 0.0);
                }
                assert_eq!(perlin2(Vec2::new(x as f32, y as f32), seed), 0.0);
            }
        }
    }
}

#[test]
fn perlin_noise_stays_in_range_and_is_deterministic() {
    let g = Perlin::new(3);
    let (mut lo, mut hi) = (0.0f32, 0.0f32);
    let mut state = 1u64;
    for _ in 0..200_000 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let v = |s: u64, k: u32| ((s >> k) & 0xffff) as f32 / 65536.0 * 20.0 - 10.0;
        let p = Vec3::new(v(state, 0), v(state, 16), v(state, 32));
        let n = g.noise3(p);
        assert!((-1.0..=1.0).contains(&n), "{p}: {n}");
        lo = lo.min(n);
        hi = hi.max(n);
        let m = g.noise2(p.truncate());
        assert!((-1.0..=1.0).contains(&m));
    }
    // It does use most of its range.
    assert!(lo < -0.6 && hi > 0.6, "{lo} {hi}");
    let p = Vec3::new(1.3, -2.7, 0.45);
    assert_eq!(perlin3(p, 9), perlin3(p, 9));
    assert_ne!(perlin3(p, 9), perlin3(p, 10));
    assert_eq!(perlin3(Vec3::NAN, 1), 0.0);
    // Continuous: nearby points have nearby values.
    assert!((perlin3(p, 9) - perlin3(p + Vec3::splat(1e-4), 9)).abs() < 1e-3);
}

#[test]
fn fractal_sums_keep_their_ranges() {
    let f = Fractal {
        octaves: 6,
        ..Fractal::default()
    };
    let gens = f.octave_generators();
    for i in 0..2000 {
        let p = Vec3::new(i as f32 * 0.137, i as f32 * 0.071, 1.5);
        let v = fbm3(p, &f, &gens);
        assert!((-1.0..=1.0).contains(&v));
        let t = turbulence2(p.truncate(), &f, &gens);
        assert!((0.0..=1.0).contains(&t));
    }
    assert!(Fractal { octaves: 0, ..f }.validate().is_err());
    assert!(Fractal { gain: 1.5, ..f }.validate().is_err());
}

#[test]
fn terrain_and_procedural_textures() {
    let t = Terrain {
        resolution: 32,
        ..Terrain::default()
    };
    let mesh = t.mesh().unwrap();
    assert_eq!(mesh.positions().len(), 33 * 33);
    assert_eq!(mesh.triangle_count(), 2 * 32 * 32);
    assert!(mesh.positions().iter().all(|p| p.y.abs() <= t.height));
    // Normals face up and agree with the faces.
    let (p, n) = (mesh.positions(), mesh.normals());
    assert!(n.iter().all(|n| n.y > 0.0));
    for tri in mesh.indices().chunks(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| p[i as usize]);
        assert!((b - a).cross(c - a).y > 0.0);
    }
    assert_eq!(mesh, t.mesh().unwrap());
    assert!(Terrain { size: -1.0, ..t }.mesh().is_err());
    for kind in [Procedural::Marble, Procedural::Wood, Procedural::Clouds] {
        let a = procedural_texture(kind, 64, 32, 5).unwrap();
        assert_eq!((a.width(), a.height()), (64, 32));
        assert_eq!(a, procedural_texture(kind, 64, 32, 5).unwrap());
        assert_ne!(a, procedural_texture(kind, 64, 32, 6).unwrap());
        let distinct: HashSet<[u8; 4]> = a.texels().iter().copied().collect();
        assert!(
            distinct.len() > 50,
            "{kind:?} has {} colors",
            distinct.len()
        );
    }
    assert!(procedural_texture(Procedural::Wood, 0, 4, 1).is_err());
}

#[test]
fn expansion_stops_growing_past_its_limit() {
    let doubling = LSystem::new("F", &[('F', "FF")]).unwrap();
    assert_eq!(doubling.expand(10).len(), 1024);
    // 2^40 symbols are not built: the step after passing the limit is not taken.
    let capped = doubling.expand(40).len();
    assert!(
        capped > limner::modeling::lsystem::MAX_LENGTH
            && capped <= 2 * limner::modeling::lsystem::MAX_LENGTH
    );
}
