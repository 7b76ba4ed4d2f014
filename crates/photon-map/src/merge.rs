//! Merging photon streams (shards of one run, or independent runs of one scene): the
//! emitted counts add, so the power normalisation stays right with no rescaling of records.

use crate::error::MapError;
use crate::format::{Bounds, Contents, Header, MAX_PHOTONS};

/// Combines the headers of fully read inputs (`(name, header)` pairs, counts filled in) into
/// the header of the merged map with the given layout. Inputs from different scenes are an
/// error; returns warnings (e.g. the same seed and shard twice: correlated photons).
pub fn merge_headers(
    inputs: &[(String, Header)],
    contents: Contents,
) -> Result<(Header, Vec<String>), MapError> {
    let what = "merging photon streams";
    let Some((first_name, first)) = inputs.first() else {
        return Err(MapError::invalid(what, "no inputs"));
    };
    let mut warnings = Vec::new();
    let mut out = first.clone();
    out.contents = contents;
    out.inputs = 0;
    out.photons_emitted = 0;
    out.photons_stored = 0;
    let mut bounds = Bounds::default();
    for (k, (name, h)) in inputs.iter().enumerate() {
        if h.scene_hash != first.scene_hash {
            return Err(MapError::invalid(
                what,
                format!(
                    "{name} was traced from another scene (scene hash {:016x}) than {first_name} \
                     ({:016x}); refusing to merge",
                    h.scene_hash, first.scene_hash
                ),
            ));
        }
        if let Some((other, _)) = inputs[..k]
            .iter()
            .find(|(_, o)| o.seed == h.seed && o.shard == h.shard && o.inputs == 1 && h.inputs == 1)
        {
            warnings.push(format!(
                "{name} and {other} have the same seed {} and shard {}/{}: their photons are \
                 the same paths, not independent ones",
                h.seed, h.shard.0, h.shard.1
            ));
        }
        let sum = |a: u64, b: u64| {
            a.checked_add(b)
                .ok_or_else(|| MapError::invalid(what, "photon counts overflow"))
        };
        out.photons_emitted = sum(out.photons_emitted, h.photons_emitted)?;
        out.photons_stored = sum(out.photons_stored, h.photons_stored)?;
        out.inputs = out.inputs.saturating_add(h.inputs);
        bounds.add_box(h.bounds);
    }
    if out.photons_stored > MAX_PHOTONS {
        return Err(MapError::invalid(
            what,
            format!("{} photons is more than a map holds", out.photons_stored),
        ));
    }
    if inputs.len() > 1 {
        // A merged map is no longer one shard.
        out.shard = (0, 1);
    }
    out.bounds = bounds.0;
    out.tool = format!(
        "photon-balance {} from {}",
        env!("CARGO_PKG_VERSION"),
        first.tool
    );
    Ok((out, warnings))
}
