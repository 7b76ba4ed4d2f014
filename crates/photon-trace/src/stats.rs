//! What happened to the photons of a run: the counts printed to stderr and written by `--stats`.

use std::ops::AddAssign;

use serde::Serialize;

/// The fate of every emitted photon; `emitted` is the sum of the others.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Photons emitted (the samples of the light's emission, whatever became of them).
    pub emitted: u64,
    /// Stored on a receiver after at least one specular bounce (paths L S+ D).
    pub stored: u64,
    /// Ended by Russian roulette, a black surface, or emitted with zero power.
    pub absorbed: u64,
    /// Left the scene.
    pub escaped: u64,
    /// Reached a receiver with no specular bounce before: direct light, not a caustic.
    pub direct: u64,
    /// Stopped by the bounce cap (a safety net; should be rare).
    pub capped: u64,
}

impl AddAssign for Counts {
    fn add_assign(&mut self, o: Counts) {
        self.emitted += o.emitted;
        self.stored += o.stored;
        self.absorbed += o.absorbed;
        self.escaped += o.escaped;
        self.direct += o.direct;
        self.capped += o.capped;
    }
}

/// Per-light emission summary.
#[derive(Clone, Debug, Serialize)]
pub struct LightStats {
    pub name: String,
    /// Its power (W, the mean of its channels), by which the run's photons are split.
    pub power: f64,
    /// Photons of the whole run (all shards) emitted by this light: at least one for every
    /// light with power when the run has that many photons.
    pub photons: u64,
    /// Sum of the solid angles of the cones aimed at the specular objects (sr; an upper bound
    /// of the union's solid angle; 4 pi for uniform emission).
    pub cone_solid_angle: f64,
    /// Solid angle of the projection map's marked cells (sr), when one is used.
    pub map_solid_angle: Option<f64>,
}

/// The `--stats` JSON document.
#[derive(Clone, Debug, Serialize)]
pub struct TraceStats {
    pub scene: String,
    pub seed: u64,
    pub shard: String,
    /// Where the emission's numbers came from (`r2` or `random`).
    pub sequence: String,
    /// Photons of the whole run (all shards together).
    pub photons_total: u64,
    pub photons_emitted: u64,
    pub photons_stored: u64,
    pub photons_absorbed: u64,
    pub photons_escaped: u64,
    pub photons_direct: u64,
    pub photons_capped: u64,
    pub seconds: f64,
    pub photons_per_second: f64,
    pub threads: usize,
    /// Peak resident set size of the process (VmHWM) when known, bytes (the tool fills it in
    /// at the end).
    pub peak_rss_bytes: Option<u64>,
    pub lights: Vec<LightStats>,
}

impl TraceStats {
    /// Lines to print as warnings: lights with power that got no photon (fewer photons in the
    /// run than lights), whose caustics are missing from the map.
    pub fn warnings(&self) -> Vec<String> {
        self.lights
            .iter()
            .filter(|l| l.power > 0.0 && l.photons == 0)
            .map(|l| {
                format!(
                    "light `{}` ({:e} W) got none of the run's {} photons: its caustics are missing (give --photons at least the number of lights, {})",
                    l.name,
                    l.power,
                    self.photons_total,
                    self.lights.len()
                )
            })
            .collect()
    }

    /// The summary line printed to stderr (with each light's photons when there are several).
    pub fn summary(&self) -> String {
        let per_light = if self.lights.len() > 1 {
            let list: Vec<String> = self
                .lights
                .iter()
                .map(|l| format!("{} {}", l.name, l.photons))
                .collect();
            format!("; photons per light: {}", list.join(", "))
        } else {
            String::new()
        };
        format!(
            "photon-trace: {} emitted, {} stored, {} absorbed, {} escaped, {} direct, {} capped in {:.2} s ({:.0} photons/s, {} threads){per_light}",
            self.photons_emitted,
            self.photons_stored,
            self.photons_absorbed,
            self.photons_escaped,
            self.photons_direct,
            self.photons_capped,
            self.seconds,
            self.photons_per_second,
            self.threads
        )
    }
}
