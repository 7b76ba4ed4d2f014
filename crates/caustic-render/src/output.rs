//! Writing the image: a ONE-part float32 OpenEXR with the channels `R`, `G`, `B` (beauty),
//! `direct.R` ... `specular.B` and `receiver.Y` (the mask of [`Layers::receiver`]) (the names Blender, Nuke and OpenEXR's tools group into layers;
//! the exr crate would write separate `Layer`s as a multi-part file, which many readers show only
//! the first part of), and an sRGB PNG preview. Both are written to a temporary file in the
//! destination directory and renamed into place, so a reader never sees half a file.

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use glam::Vec3;

use crate::film::Layers;

/// The EXR channel names, in the order `write_exr` builds them (the file stores them sorted).
pub const CHANNELS: [&str; 13] = [
    "R",
    "G",
    "B",
    "direct.R",
    "direct.G",
    "direct.B",
    "caustic.R",
    "caustic.G",
    "caustic.B",
    "specular.R",
    "specular.G",
    "specular.B",
    "receiver.Y",
];

/// Writes `path` atomically (see `tool_support::Output`: nothing half-written is ever seen,
/// special files are written into, the umask decides the mode).
fn write_atomically(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    tool_support::write_atomically(path, |w| write(w))
}

/// The one-part EXR: 13 float32 channels, lossless ZIP compression, no exposure applied.
pub fn write_exr(path: &Path, layers: &Layers) -> Result<()> {
    use exr::prelude::*;
    let size = Vec2(layers.width as usize, layers.height as usize);
    let channel = |name: &str, img: &[Vec3], c: usize| -> AnyChannel<FlatSamples> {
        AnyChannel::new(name, FlatSamples::F32(img.iter().map(|v| v[c]).collect()))
    };
    let sources = [
        ("", &layers.beauty),
        ("direct.", &layers.direct),
        ("caustic.", &layers.caustic),
        ("specular.", &layers.specular),
    ];
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (prefix, img) in sources {
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            list.push(channel(&format!("{prefix}{name}"), img, c));
        }
    }
    list.push(AnyChannel::new(
        "receiver.Y",
        FlatSamples::F32(layers.receiver.clone()),
    ));
    let layer = Layer::new(
        size,
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |w| {
        // exr wants Write + Seek: write into memory, then copy.
        let mut buf = std::io::Cursor::new(Vec::new());
        image
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| anyhow::anyhow!("encoding EXR: {e}"))?;
        w.write_all(buf.get_ref())?;
        Ok(())
    })
}

/// Reads back an EXR written by [`write_exr`] (one part, the thirteen channels).
pub fn read_exr(path: &Path) -> Result<crate::film::Layers> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| anyhow::anyhow!("{}: reading EXR: {e}", path.display()))?;
    if image.layer_data.len() != 1 {
        anyhow::bail!(
            "{}: {} parts, expected one",
            path.display(),
            image.layer_data.len()
        );
    }
    let layer = &image.layer_data[0];
    let (w, h) = (layer.size.0, layer.size.1);
    let mut planes: Vec<Vec<Vec3>> = vec![vec![Vec3::ZERO; w * h]; 4];
    let mut receiver = vec![0.0; w * h];
    let mut seen = 0;
    for ch in &layer.channel_data.list {
        let name = ch.name.to_string();
        if name == "receiver.Y" {
            receiver = ch.sample_data.values_as_f32().collect();
            seen += 1;
            continue;
        }
        let (plane, c) = match name.split_once('.') {
            None => (0, name.as_str()),
            Some(("direct", c)) => (1, c),
            Some(("caustic", c)) => (2, c),
            Some(("specular", c)) => (3, c),
            _ => continue,
        };
        let Some(c) = ["R", "G", "B"].iter().position(|&s| s == c) else {
            continue;
        };
        for (px, v) in planes[plane].iter_mut().zip(ch.sample_data.values_as_f32()) {
            px[c] = v;
        }
        seen += 1;
    }
    if seen != CHANNELS.len() {
        anyhow::bail!(
            "{}: {seen} of the {} expected channels",
            path.display(),
            CHANNELS.len()
        );
    }
    let specular = planes.pop().unwrap_or_default();
    let caustic = planes.pop().unwrap_or_default();
    let direct = planes.pop().unwrap_or_default();
    let beauty = planes.pop().unwrap_or_default();
    Ok(crate::film::Layers {
        width: w as u32,
        height: h as u32,
        beauty,
        direct,
        caustic,
        specular,
        receiver,
    })
}

/// sRGB transfer function of a linear value in [0, 1].
fn srgb(u: f32) -> f32 {
    if u <= 0.003_130_8 {
        12.92 * u
    } else {
        1.055 * u.powf(1.0 / 2.4) - 0.055
    }
}

/// The exposure (stops) that maps the 99th percentile of the beauty's luminance to 1, so a
/// preview shows the scene whatever the lights' units; bright caustic cores may clip. 0 for
/// an image with no light.
pub fn auto_exposure(layers: &Layers) -> f32 {
    let mut lum: Vec<f32> = layers
        .beauty
        .iter()
        .map(|&c| crate::adaptive::luminance(c))
        .filter(|l| l.is_finite() && *l > 0.0)
        .collect();
    if lum.is_empty() {
        return 0.0;
    }
    let k = ((lum.len() - 1) as f64 * 0.99) as usize;
    let (_, p99, _) = lum.select_nth_unstable_by(k, f32::total_cmp);
    -p99.log2()
}

/// 8-bit sRGB preview of the beauty layer, scaled by 2^exposure and clipped.
pub fn preview_rgb8(layers: &Layers, exposure: f32) -> Vec<u8> {
    let scale = 2f32.powf(exposure);
    let mut out = Vec::with_capacity(layers.beauty.len() * 3);
    for v in &layers.beauty {
        for c in 0..3 {
            let u = (v[c] * scale).clamp(0.0, 1.0);
            let u = if u.is_finite() { u } else { 0.0 };
            out.push((srgb(u) * 255.0 + 0.5) as u8);
        }
    }
    out
}

pub fn write_png(path: &Path, layers: &Layers, exposure: f32) -> Result<()> {
    use image::ImageEncoder;
    let rgb = preview_rgb8(layers, exposure);
    write_atomically(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                &rgb,
                layers.width,
                layers.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| anyhow::anyhow!("encoding PNG: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layers() -> Layers {
        let (w, h) = (5u32, 3u32);
        let n = (w * h) as usize;
        let f = |k: f32| -> Vec<Vec3> {
            (0..n)
                .map(|i| Vec3::new(k + i as f32, k * 2.0 + i as f32, k * 3.0 - i as f32))
                .collect()
        };
        Layers {
            width: w,
            height: h,
            beauty: f(1.0),
            direct: f(10.0),
            caustic: f(100.0),
            specular: f(1000.0),
            receiver: (0..n).map(|i| (i % 3) as f32 / 2.0).collect(),
        }
    }

    #[test]
    fn auto_exposure_maps_the_99th_percentile_to_white() {
        let mut l = layers();
        l.beauty = (0..1000).map(|i| Vec3::splat(i as f32 * 0.01)).collect();
        // The 99th percentile of the non-zero luminances 0.01 .. 9.99 is 9.89.
        let e = auto_exposure(&l);
        assert!((2f32.powf(e) * 9.89 - 1.0).abs() < 1e-3, "{e}");
        // Scaling the image by 8 lowers the exposure by 3 stops: the preview is the same.
        l.beauty.iter_mut().for_each(|c| *c *= 8.0);
        assert!((auto_exposure(&l) - (e - 3.0)).abs() < 1e-4);
        l.beauty.iter_mut().for_each(|c| *c = Vec3::ZERO);
        assert_eq!(auto_exposure(&l), 0.0);
    }

    #[test]
    fn exr_is_one_part_with_the_thirteen_channels() {
        use exr::prelude::*;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let l = layers();
        write_exr(&path, &l).unwrap();
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        assert_eq!(image.layer_data.len(), 1, "one part");
        let layer = &image.layer_data[0];
        assert_eq!(layer.size, Vec2(5, 3));
        let mut names: Vec<String> = layer
            .channel_data
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        names.sort();
        let mut want: Vec<String> = CHANNELS.iter().map(|s| s.to_string()).collect();
        want.sort();
        assert_eq!(names, want);
        for ch in &layer.channel_data.list {
            let FlatSamples::F32(v) = &ch.sample_data else {
                panic!("{} is not f32", ch.name);
            };
            let name = ch.name.to_string();
            if name == "receiver.Y" {
                assert_eq!(v, &l.receiver);
                continue;
            }
            let (img, c) = match name.split_once('.') {
                None => (&l.beauty, name.as_str()),
                Some(("direct", c)) => (&l.direct, c),
                Some(("caustic", c)) => (&l.caustic, c),
                Some(("specular", c)) => (&l.specular, c),
                _ => panic!("{name}"),
            };
            let c = ["R", "G", "B"].iter().position(|&s| s == c).unwrap();
            let expect: Vec<f32> = img.iter().map(|p| p[c]).collect();
            assert_eq!(v, &expect, "{name}");
        }
        assert_eq!(read_exr(&path).unwrap(), l);
        // No temporary left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn png_preview_round_trips_size_and_srgb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.png");
        let mut l = layers();
        l.beauty = vec![Vec3::new(0.0, 0.18, 1.0); 15];
        l.beauty[1] = Vec3::new(f32::NAN, 5.0, -1.0);
        write_png(&path, &l, 0.0).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (5, 3));
        let p = img.get_pixel(0, 0).0;
        assert_eq!(p[0], 0);
        assert_eq!(p[2], 255);
        assert!((p[1] as i32 - 118).abs() <= 1, "{}", p[1]); // sRGB(0.18) ~ 0.461
        assert_eq!(img.get_pixel(1, 0).0, [0, 255, 0]);
    }

    #[test]
    fn unwritable_destination_is_an_error_not_a_panic() {
        let l = layers();
        let err = write_exr(Path::new("/nonexistent-dir-xyz/out.exr"), &l).unwrap_err();
        assert!(format!("{err:#}").contains("nonexistent-dir-xyz"));
    }
}
