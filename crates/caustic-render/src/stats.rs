//! Counters gathered per thread while rendering a view, summed at the end and reported (users
//! read them to tune `--nearest` and `--max-radius`).

use serde::Serialize;

/// What tracing a set of samples counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    /// Eye rays (one per sample).
    pub eye_rays: u64,
    /// Eye paths that gather only the caustic, once per pixel over its footprint.
    pub caustic_paths: u64,
    /// Reflection and refraction rays spawned at mirrors and dielectrics.
    pub specular_rays: u64,
    /// Shadow rays towards the lights.
    pub shadow_rays: u64,
    /// Photon map searches made.
    pub photon_lookups: u64,
    /// Receiver points where a search was skipped because no photon could lie within R
    /// (outside the map's bounding box grown by R).
    pub lookups_skipped: u64,
    /// Sum over the lookups of the photons found.
    pub photons_found: u64,
    /// Sum over the lookups of the estimate's radius.
    pub radius_sum: f64,
    /// Samples with a non-finite value, dropped from the image (a bug if ever non-zero).
    pub non_finite_samples: u64,
    /// Specular branches cut at the depth limit.
    pub depth_limit_hits: u64,
    /// Estimates over the pixel's footprint, and over a disc (where the footprint held too
    /// few photons, or was unusable), in the footprint and auto kernels.
    pub footprint_estimates: u64,
    pub disc_estimates: u64,
}

impl Counters {
    pub fn add(&mut self, o: &Counters) {
        self.eye_rays += o.eye_rays;
        self.caustic_paths += o.caustic_paths;
        self.specular_rays += o.specular_rays;
        self.shadow_rays += o.shadow_rays;
        self.photon_lookups += o.photon_lookups;
        self.lookups_skipped += o.lookups_skipped;
        self.photons_found += o.photons_found;
        self.radius_sum += o.radius_sum;
        self.non_finite_samples += o.non_finite_samples;
        self.depth_limit_hits += o.depth_limit_hits;
        self.footprint_estimates += o.footprint_estimates;
        self.disc_estimates += o.disc_estimates;
    }

    pub fn rays_traced(&self) -> u64 {
        self.eye_rays + self.caustic_paths + self.specular_rays + self.shadow_rays
    }

    pub fn mean_photons_found(&self) -> f64 {
        if self.photon_lookups == 0 {
            0.0
        } else {
            self.photons_found as f64 / self.photon_lookups as f64
        }
    }

    pub fn mean_radius(&self) -> f64 {
        if self.photon_lookups == 0 {
            0.0
        } else {
            self.radius_sum / self.photon_lookups as f64
        }
    }
}

/// The report of one rendered view (stderr and `--stats` JSON).
#[derive(Clone, Debug, Default, Serialize)]
pub struct ViewStats {
    pub camera: String,
    pub width: u32,
    pub height: u32,
    pub output: String,
    pub samples: u64,
    pub pixels_refined: u64,
    /// Scene (with its BVH) and map loading, shared by every view of the run.
    pub seconds_load: f64,
    pub seconds_render: f64,
    pub rays_traced: u64,
    pub eye_rays: u64,
    pub specular_rays: u64,
    pub shadow_rays: u64,
    pub photon_lookups: u64,
    pub lookups_skipped: u64,
    pub mean_photons_found: f64,
    pub mean_radius: f64,
    pub non_finite_samples: u64,
    pub depth_limit_hits: u64,
    pub footprint_estimates: u64,
    pub disc_estimates: u64,
    /// The caustic's relative error predicted from the photons its estimates used (see
    /// `progressive::Accumulation::predicted_error`).
    pub predicted_rel_error: Option<f64>,
}

impl ViewStats {
    pub fn new(camera: &str, width: u32, height: u32, c: &Counters) -> ViewStats {
        ViewStats {
            camera: camera.to_string(),
            width,
            height,
            samples: c.eye_rays,
            rays_traced: c.rays_traced(),
            eye_rays: c.eye_rays,
            specular_rays: c.specular_rays,
            shadow_rays: c.shadow_rays,
            photon_lookups: c.photon_lookups,
            lookups_skipped: c.lookups_skipped,
            mean_photons_found: c.mean_photons_found(),
            mean_radius: c.mean_radius(),
            non_finite_samples: c.non_finite_samples,
            depth_limit_hits: c.depth_limit_hits,
            footprint_estimates: c.footprint_estimates,
            disc_estimates: c.disc_estimates,
            ..Default::default()
        }
    }

    /// One line for stderr.
    pub fn line(&self) -> String {
        format!(
            "view {} {}x{}: load {:.3} s (shared), render {:.2} s, {} samples ({} pixels refined), {} rays \
             ({} eye, {} specular, {} shadow), {} photon lookups ({} skipped), \
             mean {:.1} photons found, mean radius {:.4}{}{}, {} non-finite samples -> {}",
            self.camera,
            self.width,
            self.height,
            self.seconds_load,
            self.seconds_render,
            self.samples,
            self.pixels_refined,
            self.rays_traced,
            self.eye_rays,
            self.specular_rays,
            self.shadow_rays,
            self.photon_lookups,
            self.lookups_skipped,
            self.mean_photons_found,
            self.mean_radius,
            if self.footprint_estimates + self.disc_estimates > 0 {
                format!(
                    " ({} over the footprint, {} over a disc)",
                    self.footprint_estimates, self.disc_estimates
                )
            } else {
                String::new()
            },
            self.predicted_rel_error.map_or(String::new(), |e| format!(
                ", predicted relative error {e:.4}"
            )),
            self.non_finite_samples,
            self.output
        )
    }
}

/// One map of a (progressive) run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MapStats {
    pub map: String,
    pub photons_emitted: u64,
    pub photons_stored: u64,
    pub seconds_load: f64,
    /// The photons this map's disc asked for: the paper's N, and the auto kernel's N_min
    /// (both shrink from map to map: progressive.rs).
    pub nearest: usize,
    pub min_photons: usize,
    /// After this map, over the views (the worst).
    pub predicted_rel_error: Option<f64>,
}

/// The whole run's report.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RenderStats {
    pub scene: String,
    /// The first map (its load time is `seconds_load_map`); `maps` lists them all.
    pub map: String,
    pub maps: Vec<MapStats>,
    /// Whether `--target-error` was reached (None without one).
    pub target_reached: Option<bool>,
    pub photons_stored: u64,
    pub photons_emitted: u64,
    pub map_balanced: bool,
    pub seconds_load_scene: f64,
    pub seconds_load_map: f64,
    /// The kernel: knn, footprint or auto.
    pub estimate: String,
    pub nearest: usize,
    pub min_photons: usize,
    pub max_blur: f32,
    pub max_radius: f32,
    pub filter: String,
    pub spp: usize,
    pub adaptive: bool,
    pub threads: usize,
    pub views: Vec<ViewStats>,
}
