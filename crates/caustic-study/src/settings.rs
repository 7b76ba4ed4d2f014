//! The settings the study sweeps: one line each, its name (the curve's label and the CSV's
//! `estimate` column), the photon-trace flags (the emission) and the caustic-render flags (the
//! estimate) it stands for, passed through as they are (so a new flag needs no change here but
//! its line). Settings with the same trace flags share one traced map. The columns `nearest`,
//! `max_radius`, `spp` of the CSV are what the renderer's `--stats` says it used, not what is
//! written here.
//!
//! The paper's estimate (`knn-*`, `cone-*`) with the paper's independent random emission; the
//! footprint kernels with the low-discrepancy emission (the defaults); and the crossings
//! (`knn-100-r2`, `auto-32-random`) that tell the two changes apart. `cone1-200-r2` is the
//! paper's disc with the cone filter at k = 1 (weights falling to zero at the rim, where
//! evenly spread photons enter and leave the disc) on the low-discrepancy map: the best on the
//! smooth mirror caustic.

/// One setting.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Setting {
    pub name: String,
    /// photon-trace's flags.
    pub trace: Vec<String>,
    /// caustic-render's flags.
    pub flags: Vec<String>,
}

/// (name, photon-trace flags, caustic-render flags, in `--quick`).
pub const SETTINGS: &[(&str, &str, &str, bool)] = &[
    (
        "knn-20",
        "--sequence random",
        "--estimate knn --nearest 20",
        false,
    ),
    (
        "knn-50",
        "--sequence random",
        "--estimate knn --nearest 50",
        false,
    ),
    (
        "knn-100",
        "--sequence random",
        "--estimate knn --nearest 100",
        true,
    ),
    (
        "knn-200",
        "--sequence random",
        "--estimate knn --nearest 200",
        false,
    ),
    (
        "knn-500",
        "--sequence random",
        "--estimate knn --nearest 500",
        false,
    ),
    (
        "knn-1000",
        "--sequence random",
        "--estimate knn --nearest 1000",
        false,
    ),
    (
        "cone-100",
        "--sequence random",
        "--estimate knn --nearest 100 --filter cone",
        false,
    ),
    (
        "knn-100-r2",
        "--sequence r2",
        "--estimate knn --nearest 100",
        false,
    ),
    (
        "cone1-200-r2",
        "--sequence r2",
        "--estimate knn --nearest 200 --filter cone --cone-k 1 --spp 2",
        true,
    ),
    ("footprint", "--sequence r2", "--estimate footprint", false),
    (
        "auto-16",
        "--sequence r2",
        "--estimate auto --min-photons 16",
        false,
    ),
    (
        "auto-32",
        "--sequence r2",
        "--estimate auto --min-photons 32",
        true,
    ),
    (
        "auto-64",
        "--sequence r2",
        "--estimate auto --min-photons 64",
        false,
    ),
    (
        "auto-100",
        "--sequence r2",
        "--estimate auto --min-photons 100",
        false,
    ),
    (
        "auto-32-blur2",
        "--sequence r2",
        "--estimate auto --min-photons 32 --max-blur 2",
        false,
    ),
    (
        "auto-32-blur8",
        "--sequence r2",
        "--estimate auto --min-photons 32 --max-blur 8",
        false,
    ),
    (
        "auto-32-random",
        "--sequence random",
        "--estimate auto --min-photons 32",
        false,
    ),
];

/// The settings of the many-views study (trace and balance once, every camera rendered).
pub const VIEWS_SETTINGS: &[&str] = &["knn-100", "auto-32"];

/// Photons emitted, swept per scene.
pub const PHOTONS: &[u64] = &[
    10_000, 30_000, 100_000, 300_000, 1_000_000, 3_000_000, 10_000_000, 30_000_000,
];
pub const PHOTONS_QUICK: &[u64] = &[10_000, 100_000];

/// Photons emitted for the many-views study.
pub const VIEWS_PHOTONS: &[u64] = &[100_000, 1_000_000, 10_000_000];
pub const VIEWS_PHOTONS_QUICK: &[u64] = &[100_000];

/// The table's settings (`quick`: only those marked for it).
pub fn settings(quick: bool) -> Vec<Setting> {
    SETTINGS
        .iter()
        .filter(|s| s.3 || !quick)
        .map(|&(name, trace, flags, _)| Setting {
            name: name.to_string(),
            trace: trace.split_whitespace().map(String::from).collect(),
            flags: flags.split_whitespace().map(String::from).collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_the_views_setting_exists() {
        let all = settings(false);
        let mut names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), all.len());
        for v in VIEWS_SETTINGS {
            assert!(all.iter().any(|s| s.name == *v));
            assert!(settings(true).iter().any(|s| s.name == *v));
        }
        assert!(settings(true).len() < all.len());
        // CSV-safe names.
        assert!(names.iter().all(|n| !n.contains([',', '"', '\n'])));
    }
}
