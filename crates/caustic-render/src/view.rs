//! Rendering one view: a pass of `spp` stratified jittered samples per pixel over tiles in
//! parallel, then, in adaptive mode, extra samples in the pixels that differ from a neighbour.
//! Every pixel's samples come from its own generator stream, so the image does not depend on
//! the thread count or the scheduling.

use glam::Vec3;
use rayon::prelude::*;
use scene::Camera;

use crate::adaptive::pixels_to_refine;
use crate::film::{Layers, PixelSum};
use crate::sampling::{Rng, stratified};
use crate::stats::Counters;
use crate::whitted::{ThreadState, Whitted};

/// Tile side in pixels.
const TILE: u32 = 16;

/// Adaptive sampling: refine pixels whose beauty contrast to a neighbour exceeds `threshold`
/// with `extra_spp` more samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub threshold: f32,
    pub extra_spp: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewSettings {
    pub spp: usize,
    pub adaptive: Option<Adaptive>,
    pub seed: u64,
}

/// A rendered view.
pub struct ViewResult {
    pub layers: Layers,
    pub counters: Counters,
    pub pixels_refined: u64,
}

/// What a caller is told while a view renders (e.g. to draw a progress bar).
pub trait Progress: Sync {
    /// A pass over `tiles` tiles begins (the first pass, then the adaptive one).
    fn pass(&self, _tiles: u64) {}
    /// One more tile of the current pass is done (called from the worker threads).
    fn tile_done(&self) {}
}

/// No progress to report.
impl Progress for () {}

/// Renders `camera` (whose width and height give the resolution).
pub fn render_view(
    tracer: &Whitted,
    camera: &Camera,
    settings: &ViewSettings,
    nearest: usize,
    progress: &dyn Progress,
) -> ViewResult {
    let (w, h) = (camera.width, camera.height);
    // Square tiles: successive photon searches revisit the same part of the map (measured: no
    // faster than rows on the ring scene, kept for its smaller working set per task).
    let (tw, th) = (TILE, TILE);
    let tiles_x = w.div_ceil(tw);
    let tiles = tiles_x * h.div_ceil(th);
    let pass = |pass_id: u64, spp: usize, mask: Option<&[bool]>| -> (Vec<PixelSum>, Counters) {
        let done: Vec<(u32, Vec<PixelSum>, Counters)> = (0..tiles)
            .into_par_iter()
            .map_init(
                || (ThreadState::new(nearest), Vec::new()),
                |(st, offsets), tile| {
                    st.counters = Counters::default();
                    let (x0, y0) = ((tile % tiles_x) * tw, (tile / tiles_x) * th);
                    let (x1, y1) = ((x0 + tw).min(w), (y0 + th).min(h));
                    let mut sums = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
                    for y in y0..y1 {
                        for x in x0..x1 {
                            let i = y as usize * w as usize + x as usize;
                            let mut sum = PixelSum::default();
                            if mask.is_none_or(|m| m[i]) {
                                let stream = (pass_id << 40) ^ i as u64;
                                let mut rng = Rng::new(settings.seed, stream);
                                stratified(spp, &mut rng, offsets);
                                for &(dx, dy) in offsets.iter() {
                                    let ray = camera.ray(x as f32 + dx, y as f32 + dy);
                                    let s = tracer.radiance(&ray, st);
                                    if !sum.add(&s) {
                                        st.counters.non_finite_samples += 1;
                                    }
                                }
                            }
                            sums.push(sum);
                        }
                    }
                    progress.tile_done();
                    (tile, sums, st.counters)
                },
            )
            .collect();
        let mut counters = Counters::default();
        let mut image = vec![PixelSum::default(); w as usize * h as usize];
        for (tile, sums, c) in done {
            counters.add(&c);
            let (x0, y0) = ((tile % tiles_x) * tw, (tile / tiles_x) * th);
            let x1 = (x0 + tw).min(w);
            let row = (x1 - x0) as usize;
            for (k, chunk) in sums.chunks(row).enumerate() {
                let start = (y0 as usize + k) * w as usize + x0 as usize;
                image[start..start + row].copy_from_slice(chunk);
            }
        }
        (image, counters)
    };

    progress.pass(tiles as u64);
    let (mut sums, mut counters) = pass(0, settings.spp, None);
    let mut pixels_refined = 0;
    if let Some(a) = settings.adaptive
        && a.extra_spp > 0
    {
        let first = Layers::from_sums(w, h, &sums);
        // Pairs darker than a small fraction of the image's mean are not refined.
        let mean = first.beauty.iter().copied().sum::<Vec3>() / first.beauty.len().max(1) as f32;
        let floor = 1e-3 * crate::adaptive::luminance(mean).max(1e-12);
        let mask = pixels_to_refine(w, h, &first.beauty, a.threshold, floor);
        pixels_refined = mask.iter().filter(|&&b| b).count() as u64;
        progress.pass(tiles as u64);
        let (extra, c) = pass(1, a.extra_spp, Some(&mask));
        counters.add(&c);
        for (s, e) in sums.iter_mut().zip(&extra) {
            s.merge(e);
        }
    }
    ViewResult {
        layers: Layers::from_sums(w, h, &sums),
        counters,
        pixels_refined,
    }
}
