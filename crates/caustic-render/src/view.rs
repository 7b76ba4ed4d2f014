//! Rendering one view: a pass of `spp` stratified jittered samples per pixel over rows in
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

/// Renders `camera` (whose width and height give the resolution).
pub fn render_view(
    tracer: &Whitted,
    camera: &Camera,
    settings: &ViewSettings,
    nearest: usize,
    progress: &indicatif::ProgressBar,
) -> ViewResult {
    let (w, h) = (camera.width, camera.height);
    let pass = |pass_id: u64, spp: usize, mask: Option<&[bool]>| -> (Vec<PixelSum>, Counters) {
        let rows: Vec<(Vec<PixelSum>, Counters)> = (0..h)
            .into_par_iter()
            .map_init(
                || (ThreadState::new(nearest), Vec::new()),
                |(st, offsets), y| {
                    st.counters = Counters::default();
                    let mut row = vec![PixelSum::default(); w as usize];
                    for x in 0..w {
                        let i = y as usize * w as usize + x as usize;
                        if mask.is_some_and(|m| !m[i]) {
                            continue;
                        }
                        let stream = (pass_id << 40) ^ i as u64;
                        let mut rng = Rng::new(settings.seed, stream);
                        stratified(spp, &mut rng, offsets);
                        for &(dx, dy) in offsets.iter() {
                            let ray = camera.ray(x as f32 + dx, y as f32 + dy);
                            let s = tracer.radiance(&ray, st);
                            if !row[x as usize].add(&s) {
                                st.counters.non_finite_samples += 1;
                            }
                        }
                    }
                    progress.inc(1);
                    (row, st.counters)
                },
            )
            .collect();
        let mut counters = Counters::default();
        let mut sums = Vec::with_capacity(w as usize * h as usize);
        for (row, c) in rows {
            counters.add(&c);
            sums.extend(row);
        }
        (sums, counters)
    };

    progress.set_length(h as u64);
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
        progress.set_position(0);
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
