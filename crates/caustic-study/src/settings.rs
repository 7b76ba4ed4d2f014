//! The estimator settings the study sweeps: one line each, its name (the curve's label and the
//! CSV's `estimate` column) and the caustic-render flags it stands for, passed through as they
//! are (so a new renderer flag, `--estimate footprint` or `--map a.pm --map b.pm`, needs no
//! change here but its line). The columns `nearest`, `max_radius`, `spp` of the CSV are what the
//! renderer's `--stats` says it used, not what is written here.

/// One estimator setting.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Setting {
    pub name: String,
    pub flags: Vec<String>,
}

/// (name, caustic-render flags, in `--quick`).
pub const SETTINGS: &[(&str, &str, bool)] = &[
    ("knn-20", "--nearest 20", false),
    ("knn-50", "--nearest 50", true),
    ("knn-100", "--nearest 100", true),
    ("knn-200", "--nearest 200", false),
    ("knn-500", "--nearest 500", false),
    ("knn-1000", "--nearest 1000", false),
    ("cone-100", "--nearest 100 --filter cone", false),
    ("knn-100-1spp", "--nearest 100 --spp 1", false),
];

/// The setting of the many-views study (trace and balance once, every camera rendered).
pub const VIEWS_SETTING: &str = "knn-100";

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
        .filter(|s| s.2 || !quick)
        .map(|&(name, flags, _)| Setting {
            name: name.to_string(),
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
        assert!(all.iter().any(|s| s.name == VIEWS_SETTING));
        assert!(settings(true).iter().any(|s| s.name == VIEWS_SETTING));
        assert!(settings(true).len() < all.len());
        // CSV-safe names.
        assert!(names.iter().all(|n| !n.contains([',', '"', '\n'])));
    }
}
