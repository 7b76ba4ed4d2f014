//! The channels of an OpenEXR file, by name, as f32 planes (whatever the file's sample type),
//! and a layer's value per pixel: for the layer `caustic`, the channels `caustic.R`,
//! `caustic.G`, `caustic.B` (or a single `caustic.Y`); for `beauty` (or the empty name), the
//! unprefixed `R`, `G`, `B`.

use std::path::{Path, PathBuf};

use crate::CompareError;
use crate::compare::channel_mean;

/// Every channel of an image, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channels {
    pub width: usize,
    pub height: usize,
    pub names: Vec<String>,
    pub planes: Vec<Vec<f32>>,
}

impl Channels {
    /// Reads every channel of every part (parts must have one size).
    pub fn read(path: &Path) -> Result<Channels, CompareError> {
        use exr::prelude::*;
        let fail = |message: String| CompareError::Read {
            path: path.to_path_buf(),
            message,
        };
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_file(path)
            .map_err(|e| fail(e.to_string()))?;
        let mut out: Option<Channels> = None;
        for layer in &image.layer_data {
            let (w, h) = (layer.size.0, layer.size.1);
            let c = out.get_or_insert_with(|| Channels {
                width: w,
                height: h,
                names: Vec::new(),
                planes: Vec::new(),
            });
            if (c.width, c.height) != (w, h) {
                return Err(CompareError::PartSizes {
                    path: path.to_path_buf(),
                    a: format!("{}x{}", c.width, c.height),
                    b: format!("{w}x{h}"),
                });
            }
            for ch in &layer.channel_data.list {
                c.names.push(ch.name.to_string());
                c.planes.push(ch.sample_data.values_as_f32().collect());
            }
        }
        out.ok_or_else(|| fail("no image part".into()))
    }

    pub fn get(&self, name: &str) -> Option<&[f32]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.planes[i])
    }

    /// The value of `layer` per pixel: the mean of its R, G and B (see [`channel_mean`]), or
    /// its single Y channel.
    pub fn layer(&self, layer: &str, path: &Path) -> Result<Vec<f32>, CompareError> {
        let prefix = match layer {
            "" | "beauty" => String::new(),
            l => format!("{l}."),
        };
        let rgb = ["R", "G", "B"].map(|c| self.get(&format!("{prefix}{c}")));
        if let [Some(r), Some(g), Some(b)] = rgb {
            return Ok((0..r.len())
                .map(|i| channel_mean([r[i], g[i], b[i]]))
                .collect());
        }
        if let Some(y) = self.get(&format!("{prefix}Y")) {
            return Ok(y.to_vec());
        }
        Err(CompareError::MissingLayer {
            path: path.to_path_buf(),
            layer: layer.to_string(),
            available: self.names.join(", "),
        })
    }

    /// Writes one part with every channel, ZIP-compressed, as half floats when `half` (a third
    /// of the size, relative precision 2^-11) or as f32.
    pub fn write(&self, path: &Path, half: bool) -> Result<(), CompareError> {
        use exr::prelude::*;
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = self
            .names
            .iter()
            .zip(&self.planes)
            .map(|(name, plane)| {
                let samples = if half {
                    FlatSamples::F16(plane.iter().map(|&v| f16::from_f32(v)).collect())
                } else {
                    FlatSamples::F32(plane.clone())
                };
                AnyChannel::new(name.as_str(), samples)
            })
            .collect();
        let layer = Layer::new(
            Vec2(self.width, self.height),
            LayerAttributes::default(),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(list),
        );
        let mut buf = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer)
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| CompareError::Write {
                path: PathBuf::from(path),
                message: e.to_string(),
            })?;
        crate::atomic::write_atomically(path, buf.get_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_read_and_layers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let c = Channels {
            width: 3,
            height: 2,
            names: [
                "caustic.R",
                "caustic.G",
                "caustic.B",
                "mask.Y",
                "R",
                "G",
                "B",
            ]
            .map(String::from)
            .to_vec(),
            planes: (0..7)
                .map(|k| (0..6).map(|i| (k * 10 + i) as f32).collect())
                .collect(),
        };
        c.write(&path, false).unwrap();
        let back = Channels::read(&path).unwrap();
        assert_eq!((back.width, back.height), (3, 2));
        assert_eq!(back.get("mask.Y").unwrap(), c.get("mask.Y").unwrap());
        let caustic = back.layer("caustic", &path).unwrap();
        assert_eq!(caustic[1], (1.0 + 11.0 + 21.0) / 3.0);
        assert_eq!(back.layer("mask", &path).unwrap()[5], 35.0);
        assert_eq!(back.layer("beauty", &path).unwrap()[0], 50.0);
        let e = back.layer("direct", &path).unwrap_err().to_string();
        assert!(
            e.contains("no layer \"direct\"") && e.contains("caustic.R"),
            "{e}"
        );
        // Half floats: within 2^-11 relative.
        c.write(&path, true).unwrap();
        let h = Channels::read(&path).unwrap();
        for (a, b) in h.planes.iter().flatten().zip(back.planes.iter().flatten()) {
            assert!((a - b).abs() <= b.abs() / 2048.0, "{a} {b}");
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn not_an_exr_is_one_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.exr");
        std::fs::write(&path, b"this is not an image").unwrap();
        let e = Channels::read(&path).unwrap_err().to_string();
        assert!(e.contains("x.exr: not a readable OpenEXR file"), "{e}");
        assert_eq!(e.lines().count(), 1);
        let e = Channels::read(&dir.path().join("missing.exr"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.exr"), "{e}");
    }
}
