//! What every stiff case needs: the canonical scenes built in memory (from `scene-gen`'s meshes,
//! scaled and moved in f64 and rounded once), photons traced with `photon_trace::run` and read
//! back through the stream format, views rendered with the Whitted integrator, and the checks
//! every case makes: no NaN or Inf anywhere, and energy never created.

#![allow(dead_code)]

use caustic_render::estimate::EstimateSettings;
use caustic_render::film::{Layers, Sample};
use caustic_render::stats::Counters;
use caustic_render::view::{ViewSettings, render_view};
use caustic_render::whitted::{CausticMap, Terms, ThreadState, TraceSettings, Whitted};
use glam::{DVec3, Mat3, Quat, Vec3};
use photon_map::{Photon, PhotonMap};
use photon_trace::{Aiming, Options, Sequence, Shard, TraceStats};
use scene::{Camera, Light, LightKind, Material, Ray, Scene, TriangleDesc};
use scene_gen::{MaterialSpec, SceneSpec};

/// Where a canonical scene is put: every point p goes to `offset + scale * p` (in f64, rounded
/// to f32 once), and the light's intensity is multiplied by `intensity`.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub scale: f64,
    pub offset: DVec3,
    pub intensity: f64,
}

impl Placement {
    pub const CANONICAL: Placement = Placement {
        scale: 1.0,
        offset: DVec3::ZERO,
        intensity: 1.0,
    };

    pub fn apply(&self, p: Vec3) -> Vec3 {
        (self.offset + p.as_dvec3() * self.scale).as_vec3()
    }
}

pub fn material(spec: &MaterialSpec) -> Material {
    match *spec {
        MaterialSpec::Lambert { color, .. } => Material::Lambert {
            albedo: Vec3::splat(color),
        },
        MaterialSpec::Schlick { color, sigma, .. } => Material::Schlick {
            color: Vec3::splat(color),
            sigma,
        },
        MaterialSpec::Mirror { reflectance, .. } => Material::Mirror {
            reflectance: Vec3::splat(reflectance),
        },
        MaterialSpec::Black { .. } => Material::Black,
        MaterialSpec::Glass {
            ior,
            priority,
            ref volume,
            ..
        } => Material::Dielectric {
            ior,
            // Beer's law as the loader maps KHR_materials_volume.
            absorption: volume.as_ref().map_or(Vec3::ZERO, |v| {
                let c = v.attenuation_color.clamp(Vec3::splat(1e-6), Vec3::ONE);
                -Vec3::new(c.x.ln(), c.y.ln(), c.z.ln()) / v.attenuation_distance
            }),
            priority,
        },
    }
}

/// The camera at `eye` looking at `target` (up +y), as glTF cameras look along their -z.
pub fn look_at(eye: Vec3, target: Vec3, yfov_deg: f32, w: u32, h: u32) -> Camera {
    let f = (target - eye).normalize();
    let r = f.cross(Vec3::Y).normalize();
    let u = r.cross(f);
    Camera {
        name: "camera".into(),
        position: eye,
        rotation: Quat::from_mat3(&Mat3::from_cols(r, u, -f)),
        yfov: yfov_deg.to_radians(),
        width: w,
        height: h,
    }
}

/// The triangles of a scene-gen scene, placed.
pub fn triangles(spec: &SceneSpec, at: Placement) -> Vec<TriangleDesc> {
    let mut tris = Vec::new();
    for (k, object) in spec.objects.iter().enumerate() {
        let m = &object.mesh;
        for t in m.indices.chunks(3) {
            let i = [t[0] as usize, t[1] as usize, t[2] as usize];
            tris.push(TriangleDesc {
                positions: i.map(|i| at.apply(m.positions[i])),
                normals: Some(i.map(|i| m.normals[i])),
                colors: None,
                material: k as u32,
                object: k as u32,
            });
        }
    }
    tris
}

/// A scene-gen scene (one material per object, its point light and first camera), placed.
pub fn build(spec: &SceneSpec, at: Placement, width: u32, height: u32) -> Scene {
    let view = &spec.cameras[0];
    let light = Light {
        name: "light".into(),
        position: at.apply(spec.light_position),
        intensity: Vec3::splat((spec.light_w_per_sr as f64 * at.intensity) as f32),
        kind: LightKind::Point,
    };
    let camera = look_at(
        at.apply(view.eye),
        at.apply(view.look_at),
        view.yfov_degrees,
        width,
        height,
    );
    let materials = spec.objects.iter().map(|o| material(&o.material)).collect();
    Scene::from_triangles(
        std::path::Path::new(&spec.name),
        triangles(spec, at),
        materials,
        vec![light],
        vec![camera],
    )
    .expect("building the scene")
}

/// A traced map: the photons as stored (decoded from the stream the tracer wrote), the map
/// balanced from them, and the run's statistics.
pub struct Traced {
    pub photons: Vec<Photon>,
    pub map: PhotonMap,
    pub stats: TraceStats,
}

pub fn trace(scene: &Scene, photons: u64, seed: u64) -> Traced {
    let opts = Options {
        photons,
        seed,
        shard: Shard::WHOLE,
        aiming: Aiming::Projected,
        sequence: Sequence::R2,
    };
    let (bytes, stats) =
        photon_trace::run(scene, "stiff", 0, &opts, Vec::new(), &mut |_| {}).expect("tracing");
    let (header, stored) = photon_map::read_stream(&bytes[..], "stiff").expect("reading back");
    assert_eq!(header.photons_emitted, photons);
    assert_eq!(stored.len() as u64, stats.photons_stored);
    let c = &stats;
    assert_eq!(
        c.photons_emitted,
        c.photons_stored
            + c.photons_absorbed
            + c.photons_escaped
            + c.photons_direct
            + c.photons_capped,
        "every photon accounted for"
    );
    assert_photons_finite(&stored);
    let map = PhotonMap::balanced_in_memory(stored.clone(), photons);
    Traced {
        photons: stored,
        map,
        stats,
    }
}

pub fn assert_photons_finite(photons: &[Photon]) {
    for p in photons {
        assert!(
            p.position().is_finite() && p.power().is_finite() && p.incoming().is_finite(),
            "non-finite photon {p:?}"
        );
        assert!(p.power().min_element() >= 0.0);
    }
}

/// Energy never created by the photon tracer: the power stored (per emitted photon, the
/// map's normalisation) is at most what the lights send towards the specular objects (the sum
/// of their aiming cones' solid angles bounds the union's) times the largest reflectance or
/// transmittance along the way, `albedo`; within four standard errors of the stored mean.
/// Returns the stored power per channel.
pub fn assert_energy_not_created(scene: &Scene, t: &Traced, albedo: f32) -> DVec3 {
    let (mean, err) = stored_power(t);
    let mut sent = DVec3::ZERO;
    for (l, ls) in scene.lights.iter().zip(&t.stats.lights) {
        sent += l.intensity.as_dvec3() * ls.cone_solid_angle;
    }
    for ch in 0..3 {
        assert!(
            mean[ch] <= sent[ch] * albedo as f64 + 4.0 * err[ch],
            "energy created: channel {ch} stored {} +- {} W, lights sent {} W towards the specular objects",
            mean[ch],
            err[ch],
            sent[ch]
        );
    }
    mean
}

/// The power stored per emitted photon (W, per channel) and its standard error.
pub fn stored_power(t: &Traced) -> (DVec3, DVec3) {
    let n = t.stats.photons_emitted as f64;
    let (mut s, mut s2) = (DVec3::ZERO, DVec3::ZERO);
    for p in &t.photons {
        let q = p.power().as_dvec3();
        s += q;
        s2 += q * q;
    }
    let mean = s / n;
    let err = ((s2 / n - mean * mean).max(DVec3::ZERO) / n).map(f64::sqrt);
    (mean, err)
}

/// The paper's estimate: the N nearest within R.
pub fn settings(nearest: usize, max_radius: f32) -> EstimateSettings {
    EstimateSettings::knn(nearest, max_radius)
}

pub fn tracer<'a>(
    scene: &'a Scene,
    map: Option<&'a PhotonMap>,
    estimate: EstimateSettings,
) -> Whitted<'a> {
    Whitted {
        scene,
        caustics: map.and_then(|m| CausticMap::new(m, estimate)),
        settings: TraceSettings::default(),
    }
}

/// Renders the scene's first camera (its own resolution), `spp` samples a pixel.
pub fn render(
    scene: &Scene,
    map: Option<&PhotonMap>,
    estimate: EstimateSettings,
    spp: usize,
) -> (Layers, Counters) {
    let w = tracer(scene, map, estimate);
    let view = render_view(
        &w,
        &scene.cameras[0],
        &ViewSettings {
            spp,
            adaptive: None,
            seed: 3,
            terms: Terms::ALL,
        },
        &(),
    );
    assert_layers_finite(&view.layers);
    assert_eq!(view.counters.non_finite_samples, 0, "non-finite samples");
    (view.layers, view.counters)
}

/// One eye ray's radiance.
pub fn radiance(w: &Whitted, origin: Vec3, direction: Vec3) -> Sample {
    let estimate = w
        .caustics
        .as_ref()
        .map_or(EstimateSettings::knn(1, 0.1), |c| c.estimate);
    let mut st = ThreadState::new(&estimate);
    let s = w.radiance(&Ray::new(origin, direction.normalize()), &mut st);
    assert!(s.is_finite(), "non-finite sample {s:?}");
    assert!(s.direct.min_element() >= 0.0 && s.caustic.min_element() >= 0.0);
    s
}

pub fn assert_layers_finite(l: &Layers) {
    for layer in [&l.beauty, &l.direct, &l.caustic, &l.specular] {
        for p in layer {
            assert!(p.is_finite() && p.min_element() >= 0.0, "pixel {p}");
        }
    }
    for i in 0..l.beauty.len() {
        assert_eq!(l.beauty[i], l.direct[i] + l.caustic[i]);
    }
}

pub fn mean(layer: &[Vec3]) -> DVec3 {
    layer.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / layer.len().max(1) as f64
}

/// Relative difference, for reports and bounds.
pub fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Two triangles for the quad a, b, c, d (in order) with face normals.
pub fn quad(p: [Vec3; 4], material: u32, object: u32) -> [TriangleDesc; 2] {
    let t = |a: Vec3, b: Vec3, c: Vec3| TriangleDesc {
        positions: [a, b, c],
        normals: None,
        colors: None,
        material,
        object,
    };
    [t(p[0], p[1], p[2]), t(p[0], p[2], p[3])]
}

/// The floor y = `y`, x and z in [-half, half], facing +y.
pub fn floor_at(y: f32, half: f32, material: u32, object: u32) -> [TriangleDesc; 2] {
    quad(
        [
            Vec3::new(-half, y, -half),
            Vec3::new(-half, y, half),
            Vec3::new(half, y, half),
            Vec3::new(half, y, -half),
        ],
        material,
        object,
    )
}

/// A closed axis-aligned box, counter-clockwise seen from outside (outward normals).
pub fn cuboid(lo: Vec3, hi: Vec3, material: u32, object: u32) -> Vec<TriangleDesc> {
    let c =
        |x: usize, y: usize, z: usize| Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z]);
    let quads = [
        [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)],
        [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
        [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
        [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)],
        [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)],
        [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
    ];
    quads
        .iter()
        .flat_map(|q| quad(*q, material, object))
        .collect()
}

pub fn point_light(position: Vec3, intensity: f32) -> Light {
    Light {
        name: "light".into(),
        position,
        intensity: Vec3::splat(intensity),
        kind: LightKind::Point,
    }
}

pub fn scene_of(
    tris: Vec<TriangleDesc>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    cameras: Vec<Camera>,
) -> Scene {
    Scene::from_triangles(
        std::path::Path::new("stiff"),
        tris,
        materials,
        lights,
        cameras,
    )
    .expect("building the scene")
}

/// Mean and standard error of the power stored by `n` photons of unit power shot from
/// `origin` along `direction` with trace_photon, and the stored photons.
pub fn shoot(
    scene: &Scene,
    origin: Vec3,
    direction: Vec3,
    n: u64,
    seed: u64,
) -> (
    DVec3,
    DVec3,
    Vec<photon_trace::Caustic>,
    photon_trace::Counts,
) {
    use photon_trace::Fate;
    let (mut s, mut s2) = (DVec3::ZERO, DVec3::ZERO);
    let mut stored = Vec::new();
    let mut counts = photon_trace::Counts::default();
    for k in 0..n {
        let mut rng = photon_trace::rng::PhotonRng::new(seed, k);
        counts.emitted += 1;
        match photon_trace::trace_photon(scene, origin, direction, Vec3::ONE, &mut rng) {
            Fate::Stored(c) => {
                assert!(
                    c.position.is_finite() && c.power.is_finite() && c.incoming.is_finite(),
                    "{c:?}"
                );
                assert!(c.power.min_element() >= 0.0);
                // Energy never created: a photon carries at most its emitted power (Russian
                // roulette renormalises the survivors to it).
                assert!(c.power.max_element() <= 1.0 + 1e-6, "{c:?}");
                let p = c.power.as_dvec3();
                s += p;
                s2 += p * p;
                counts.stored += 1;
                stored.push(c);
            }
            Fate::Absorbed => counts.absorbed += 1,
            Fate::Escaped => counts.escaped += 1,
            Fate::Direct => counts.direct += 1,
            Fate::Capped => counts.capped += 1,
        }
    }
    let m = s / n as f64;
    let e = ((s2 / n as f64 - m * m).max(DVec3::ZERO) / n as f64).map(f64::sqrt);
    (m, e, stored, counts)
}
